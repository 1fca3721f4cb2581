#pragma once
// A smooth multirotor-like body trajectory (world ENU, body FLU) with its exact velocity,
// acceleration and body rate, and the IMU samples it produces (specific force and rate with
// constant biases, optional white noise): ground truth for the IMU cost and window tests.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <vector>

#include "apace/vio/imu_preintegration.hpp"

namespace apace::testing {

inline const Eigen::Vector3d kGravityWorld(0.0, 0.0, -9.81);

inline Eigen::Matrix3d body_rotation(double t) {
  return (Eigen::AngleAxisd(0.3 * std::sin(t), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(0.1 * std::sin(2 * t), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(0.08 * std::cos(1.7 * t), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}
inline Eigen::Vector3d body_position(double t) {
  return {1.5 * t + 0.2 * std::sin(2 * t), 0.5 * std::sin(1.3 * t), 1.5 + 0.1 * std::sin(3 * t)};
}
inline Eigen::Vector3d body_velocity(double t) {
  return {1.5 + 0.4 * std::cos(2 * t), 0.65 * std::cos(1.3 * t), 0.3 * std::cos(3 * t)};
}
inline Eigen::Vector3d body_acceleration(double t) {
  return {-0.8 * std::sin(2 * t), -0.845 * std::sin(1.3 * t), -0.9 * std::sin(3 * t)};
}
inline Eigen::Vector3d body_rate(double t) {
  const double h = 1e-5;
  const Eigen::AngleAxisd d(body_rotation(t - h).transpose() * body_rotation(t + h));
  return d.angle() * d.axis() / (2 * h);
}
inline Eigen::Isometry3d body_pose(double t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = body_rotation(t);
  T.translation() = body_position(t);
  return T;
}

struct TrueImuSample {
  double t = 0;
  Eigen::Vector3d accel, gyro;
};

// Samples at rate_hz over [t0, t1] (both ends included when on the grid), biases added, and
// white noise of the given densities (0: exact).
inline std::vector<TrueImuSample> imu_samples(double t0, double t1, double rate_hz, const ImuBias& bias,
                                              double accel_density = 0.0, double gyro_density = 0.0,
                                              std::uint32_t seed = 1) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  const double root_rate = std::sqrt(rate_hz);
  std::vector<TrueImuSample> out;
  for (double k = std::ceil(t0 * rate_hz - 1e-9); k / rate_hz <= t1 + 1e-12; k += 1.0) {
    const double t = k / rate_hz;
    TrueImuSample s;
    s.t = t;
    s.accel = body_rotation(t).transpose() * (body_acceleration(t) - kGravityWorld) + bias.accel_mps2 +
              accel_density * root_rate * Eigen::Vector3d(n(rng), n(rng), n(rng));
    s.gyro = body_rate(t) + bias.gyro_radps + gyro_density * root_rate * Eigen::Vector3d(n(rng), n(rng), n(rng));
    out.push_back(s);
  }
  return out;
}

// A forward-looking camera on the body: optical z along body x, x along -y, y along -z.
inline Eigen::Isometry3d forward_camera_in_body() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  T.translation() = Eigen::Vector3d(0.08, 0.025, -0.02);
  return T;
}

}  // namespace apace::testing

// The sliding window with the IMU fused (sliding_window_ba.hpp, imu_factor.hpp) on a synthetic
// flight: exact pixels and exact IMU samples with constant biases recover the perturbed poses,
// the velocities (first estimates 0.3 m/s off) and both biases; with 1 px pixel noise and the
// IMU's own noise, the fused window's poses are closer to the truth than vision alone.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "apace/vio/imu_sample_buffer.hpp"
#include "apace/vio/sliding_window_ba.hpp"
#include "support/imu_trajectory.hpp"

namespace apace {
namespace {

const StereoIntrinsics kCam{343.2, 442.1, 319.5, 239.5, 0.05};
constexpr int kKeyframes = 8;
constexpr double kKeyframeDt = 0.2;

double keyframe_time(int k) { return 0.5 + kKeyframeDt * k; }
Eigen::Isometry3d camera_at(double t) { return testing::body_pose(t) * testing::forward_camera_in_body(); }

struct Flight {
  std::unordered_map<std::int64_t, Eigen::Vector3d> points;
  std::vector<std::vector<BaObservation>> observations;
};

Flight make_flight(double pixel_sigma, std::uint32_t seed) {
  Flight f;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> x(6.0, 12.0), y(-4.0, 4.0), z(0.2, 3.0);
  std::normal_distribution<double> n(0.0, pixel_sigma);
  for (std::int64_t id = 0; id < 200; ++id) f.points[id] = Eigen::Vector3d(x(rng), y(rng), z(rng));
  for (int k = 0; k < kKeyframes; ++k) {
    const Eigen::Isometry3d T_cw = camera_at(keyframe_time(k)).inverse();
    std::vector<BaObservation> obs;
    for (const auto& [id, p] : f.points) {
      const Eigen::Vector3d pc = T_cw * p;
      const double u = kCam.fx * pc.x() / pc.z() + kCam.cx, v = kCam.fy * pc.y() / pc.z() + kCam.cy;
      if (pc.z() < 0.5 || u < 0 || v < 0 || u > 639 || v > 479) continue;
      BaObservation o;
      o.landmark_id = id;
      o.uv_left = {u + n(rng), v + n(rng)};
      if ((id + k) % 3 == 0) o.u_right = kCam.fx * (pc.x() - kCam.baseline_m) / pc.z() + kCam.cx + n(rng);
      obs.push_back(o);
    }
    f.observations.push_back(obs);
  }
  return f;
}

struct Options {
  bool imu = true;
  double pixel_sigma = 0.0;
  ImuBias bias;
  double accel_density = 0.0, gyro_density = 0.0;
  std::uint32_t seed = 1;
};

SlidingWindowBa solve_flight(const Options& o, BaSummary* summary) {
  BaConfig config;
  config.window_keyframes = kKeyframes;
  config.max_iterations = 30;
  config.imu.extrinsics = {testing::forward_camera_in_body().linear(), testing::forward_camera_in_body().translation()};
  auto ba = SlidingWindowBa::create(config, kCam);
  EXPECT_TRUE(ba.has_value());
  const Flight f = make_flight(o.pixel_sigma, o.seed);
  ImuSampleBuffer buffer;
  for (const auto& s : testing::imu_samples(0.0, 3.0, 400.0, o.bias, o.accel_density, o.gyro_density, o.seed + 100))
    EXPECT_TRUE(buffer.add(s.t, s.accel, s.gyro).has_value());
  std::mt19937 rng(o.seed + 7);
  std::normal_distribution<double> n(0.0, 1.0);
  std::unordered_map<std::int64_t, Eigen::Vector3d> noisy;
  for (const auto& [id, p] : f.points) noisy[id] = p + 0.04 * Eigen::Vector3d(n(rng), n(rng), n(rng));
  for (int k = 0; k < kKeyframes; ++k) {
    Eigen::Isometry3d T = camera_at(keyframe_time(k));
    if (k > 0) {
      T.translation() += 0.03 * Eigen::Vector3d(n(rng), n(rng), n(rng));
      const Eigen::Vector3d w = 0.01 * Eigen::Vector3d(n(rng), n(rng), n(rng));
      T.linear() = T.linear() * Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    }
    KeyframeImu motion;
    motion.velocity_world_mps = testing::body_velocity(keyframe_time(k)) + Eigen::Vector3d(0.3, -0.2, 0.1);
    if (k > 0) {
      motion.previous_keyframe_id = k - 1;
      motion.from_previous = buffer.preintegrate(keyframe_time(k - 1), keyframe_time(k), config.imu.noise, {});
      EXPECT_TRUE(motion.from_previous.has_value());
    }
    ba->add_keyframe(k, T, f.observations[k], noisy, o.imu ? &motion : nullptr);
  }
  *summary = ba->solve();
  return std::move(*ba);
}

struct Errors {
  double position_m = 0, rotation_deg = 0, velocity_mps = 0;
  double step_m = 0;  // RMS error of the translation between consecutive keyframes
};

Errors pose_errors(const SlidingWindowBa& ba, bool velocities) {
  Errors e;
  Eigen::Vector3d last_error = Eigen::Vector3d::Zero();
  for (int k = 0; k < kKeyframes; ++k) {
    Eigen::Isometry3d T;
    EXPECT_TRUE(ba.keyframe_pose(k, &T));
    const Eigen::Isometry3d truth = camera_at(keyframe_time(k));
    const Eigen::Vector3d error = T.translation() - truth.translation();
    if (k > 0) e.step_m += (error - last_error).squaredNorm() / (kKeyframes - 1);
    last_error = error;
    e.position_m = std::max(e.position_m, (T.translation() - truth.translation()).norm());
    e.rotation_deg = std::max(e.rotation_deg, Eigen::AngleAxisd(T.linear().transpose() * truth.linear()).angle() * 180.0 / M_PI);
    KeyframeImuState s;
    EXPECT_EQ(ba.keyframe_imu_state(k, &s), velocities);
    if (velocities) e.velocity_mps = std::max(e.velocity_mps, (s.velocity_world_mps - testing::body_velocity(keyframe_time(k))).norm());
  }
  e.step_m = std::sqrt(e.step_m);
  return e;
}

TEST(VisualInertialWindow, RecoversPosesVelocitiesAndBiasesFromExactData) {
  Options o;
  o.bias.accel_mps2 = {0.05, -0.04, 0.03};
  o.bias.gyro_radps = {0.004, -0.003, 0.005};
  BaSummary s;
  const SlidingWindowBa ba = solve_flight(o, &s);
  EXPECT_TRUE(s.usable);
  EXPECT_EQ(s.imu_factors, kKeyframes - 1);
  const Errors e = pose_errors(ba, true);
  KeyframeImuState last;
  ASSERT_TRUE(ba.keyframe_imu_state(kKeyframes - 1, &last));
  const double accel_bias_error = (last.bias.accel_mps2 - o.bias.accel_mps2).norm();
  const double gyro_bias_error = (last.bias.gyro_radps - o.bias.gyro_radps).norm();
  std::printf("[ vi window ] position %.2g m, rotation %.2g deg, velocity %.2g m/s, bias errors %.2g m/s^2, %.2g rad/s\n",
              e.position_m, e.rotation_deg, e.velocity_mps, accel_bias_error, gyro_bias_error);
  EXPECT_LT(e.position_m, 1e-3);
  EXPECT_LT(e.rotation_deg, 0.1);
  EXPECT_LT(e.velocity_mps, 0.01);
  EXPECT_LT(gyro_bias_error, 5e-4);   // of a 7e-3 rad/s bias
  EXPECT_LT(accel_bias_error, 0.02);  // of a 0.07 m/s^2 bias
}

// The IMU knows the motion between keyframes to a fraction of a millimetre; vision's pixel
// noise moves each keyframe by centimetres. What both leave open (the first velocity, hence a
// slow drift over the window) stays: the worst pose improves less than the steps do.
TEST(VisualInertialWindow, FusingTheImuSmoothsTheStepsBetweenNoisyKeyframes) {
  double fused = 0, vision = 0, fused_worst = 0, vision_worst = 0;
  for (std::uint32_t seed = 1; seed <= 5; ++seed) {
    Options o;
    o.pixel_sigma = 1.0;
    o.accel_density = 2.0e-3, o.gyro_density = 2.5e-4;
    o.bias.gyro_radps = {0.002, -0.001, 0.001};
    o.seed = seed;
    BaSummary s;
    const Errors f = pose_errors(solve_flight(o, &s), true);
    EXPECT_EQ(s.imu_factors, kKeyframes - 1);
    o.imu = false;
    const Errors v = pose_errors(solve_flight(o, &s), false);
    EXPECT_EQ(s.imu_factors, 0);
    fused += f.step_m, vision += v.step_m, fused_worst += f.position_m, vision_worst += v.position_m;
  }
  std::printf("[ vi window ] 1 px noise, mean of 5 windows: step error (RMS) fused %.4f m, vision only %.4f m; worst "
              "pose %.4f / %.4f m\n", fused / 5, vision / 5, fused_worst / 5, vision_worst / 5);
  EXPECT_LT(fused, 0.5 * vision);
  EXPECT_LT(fused_worst, vision_worst);
}

}  // namespace
}  // namespace apace

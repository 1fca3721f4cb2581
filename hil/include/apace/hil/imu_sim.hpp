#pragma once
// A simulated strapdown IMU (accelerometer + gyroscope) on the simulated vehicle's body frame
// (FLU, the frame of VehicleState::R): white measurement noise plus a bias random walk, seeded.
//
//   accel = R^T (a_world - g_world) + b_a + n_a     (specific force; hover level: +9.81 on body z)
//   gyro  = omega_body + b_g + n_g
//
// with g_world = (0, 0, -kGravity_mps2) (ENU, as the vehicle). Discretisation of the
// continuous-time densities at the configured rate: each sample's white noise has
// sigma = density * sqrt(rate_hz); the bias takes a random-walk step of sigma =
// density * sqrt(dt) over the time dt since the previous sample.
#include <Eigen/Core>
#include <cstdint>

#include "apace/core/error.hpp"
#include "apace/core/rng.hpp"
#include "apace/hil/vehicle.hpp"

namespace apace {

// Defaults: a consumer MEMS IMU of the Bosch BMI088 / BMI055 (D435i) class. White noise from
// the datasheets' noise densities, rounded up: accelerometer ~150-190 ug/sqrt(Hz)
// (~1.5e-3..1.9e-3 m/s^2/sqrt(Hz)), gyroscope 0.014 deg/s/sqrt(Hz) (2.44e-4 rad/s/sqrt(Hz)).
// The datasheets give no bias random walk; those two are the order of magnitude an Allan
// variance of such a sensor shows (as in Kalibr-style IMU calibrations of the D435i).
struct ImuNoiseConfig {
  double rate_hz = 400.0;                                 // sample rate, >= 200
  double accel_noise_density_mps2_per_sqrt_hz = 2.0e-3;   // white noise of the specific force
  double gyro_noise_density_radps_per_sqrt_hz = 2.5e-4;   // white noise of the body rate
  double accel_bias_random_walk_mps3_per_sqrt_hz = 4.0e-4;
  double gyro_bias_random_walk_radps2_per_sqrt_hz = 2.0e-5;

  // An error naming the first field that is not finite and positive (rate_hz: below 200).
  Status validate() const;
};

struct ImuSample {
  double t_s = 0.0;
  Eigen::Vector3d accel_body_mps2 = Eigen::Vector3d::Zero();  // measured specific force
  Eigen::Vector3d gyro_body_radps = Eigen::Vector3d::Zero();  // measured body rate
  // The true biases contained in this sample (ground truth for tests and evaluation).
  Eigen::Vector3d accel_bias_mps2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_bias_radps = Eigen::Vector3d::Zero();
};

class ImuSimulator {
 public:
  static Result<ImuSimulator> create(const ImuNoiseConfig& config, std::uint64_t seed);

  // Sets the current biases (a turn-on offset); they start at zero.
  void set_bias(const Eigen::Vector3d& accel_bias_mps2, const Eigen::Vector3d& gyro_bias_radps) noexcept;

  // One sample at t_s (strictly after the previous sample) of the vehicle in `state` with
  // world acceleration accel_world_mps2. The caller calls it once per period_s(), between
  // vehicle steps. The acceleration expected is the true one of the body, not the
  // controller's command (which lacks drag, the disturbance and the thrust limit): with
  // QuadrotorSim, (v after a step - v before it) / dt is exactly the acceleration that step
  // applied. Errors: non-finite input or time not increasing (the simulator is unchanged).
  Result<ImuSample> sample(double t_s, const VehicleState& state, const Eigen::Vector3d& accel_world_mps2);

  double period_s() const noexcept { return 1.0 / config_.rate_hz; }
  const ImuNoiseConfig& config() const noexcept { return config_; }
  const Eigen::Vector3d& accel_bias_mps2() const noexcept { return accel_bias_; }
  const Eigen::Vector3d& gyro_bias_radps() const noexcept { return gyro_bias_; }

 private:
  ImuSimulator(const ImuNoiseConfig& config, std::uint64_t seed) noexcept : config_(config), rng_(seed) {}
  Eigen::Vector3d gaussian(double sigma) noexcept;

  ImuNoiseConfig config_;
  Rng rng_;
  Eigen::Vector3d accel_bias_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_bias_ = Eigen::Vector3d::Zero();
  double t_last_ = 0.0;
  bool has_last_ = false;
};

}  // namespace apace

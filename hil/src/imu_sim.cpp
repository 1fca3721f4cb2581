// Simulated IMU (see imu_sim.hpp).
#include "apace/hil/imu_sim.hpp"

#include <cmath>
#include <string>

#include "apace/visibility/camera_axes.hpp"

namespace apace {
namespace {

bool positive(double x) { return std::isfinite(x) && x > 0; }

}  // namespace

Status ImuNoiseConfig::validate() const {
  const auto bad = [](const std::string& what) { return make_error(ErrorCode::kInvalidArgument, "imu: " + what); };
  if (!std::isfinite(rate_hz) || !(rate_hz >= 200.0)) return bad("rate_hz must be finite and >= 200");
  if (!positive(accel_noise_density_mps2_per_sqrt_hz)) {
    return bad("accel_noise_density_mps2_per_sqrt_hz must be finite and > 0");
  }
  if (!positive(gyro_noise_density_radps_per_sqrt_hz)) {
    return bad("gyro_noise_density_radps_per_sqrt_hz must be finite and > 0");
  }
  if (!positive(accel_bias_random_walk_mps3_per_sqrt_hz)) {
    return bad("accel_bias_random_walk_mps3_per_sqrt_hz must be finite and > 0");
  }
  if (!positive(gyro_bias_random_walk_radps2_per_sqrt_hz)) {
    return bad("gyro_bias_random_walk_radps2_per_sqrt_hz must be finite and > 0");
  }
  return {};
}

Result<ImuSimulator> ImuSimulator::create(const ImuNoiseConfig& config, std::uint64_t seed) {
  if (auto s = config.validate(); !s) return make_error(s.error().code, s.error().message);
  return ImuSimulator(config, seed);
}

void ImuSimulator::set_bias(const Eigen::Vector3d& accel_bias_mps2, const Eigen::Vector3d& gyro_bias_radps) noexcept {
  accel_bias_ = accel_bias_mps2;
  gyro_bias_ = gyro_bias_radps;
}

Eigen::Vector3d ImuSimulator::gaussian(double sigma) noexcept {
  // Drawn in a fixed order (x, y, z) so a seed gives the same samples on every build.
  const double x = rng_.normal();
  const double y = rng_.normal();
  const double z = rng_.normal();
  return sigma * Eigen::Vector3d(x, y, z);
}

Result<ImuSample> ImuSimulator::sample(double t_s, const VehicleState& state, const Eigen::Vector3d& accel_world_mps2) {
  if (!std::isfinite(t_s) || !state.R.allFinite() || !state.omega.allFinite() || !accel_world_mps2.allFinite()) {
    return make_error(ErrorCode::kInvalidArgument, "imu: non-finite time, attitude, body rate or acceleration");
  }
  if (has_last_ && !(t_s > t_last_)) {
    return make_error(ErrorCode::kInvalidArgument, "imu: sample time " + std::to_string(t_s) +
                                                       " s is not after the previous one");
  }
  if (has_last_) {
    const double sqrt_dt = std::sqrt(t_s - t_last_);
    accel_bias_ += gaussian(config_.accel_bias_random_walk_mps3_per_sqrt_hz * sqrt_dt);
    gyro_bias_ += gaussian(config_.gyro_bias_random_walk_radps2_per_sqrt_hz * sqrt_dt);
  }
  t_last_ = t_s;
  has_last_ = true;

  const double sqrt_rate = std::sqrt(config_.rate_hz);
  const Eigen::Vector3d g_world(0.0, 0.0, -kGravity_mps2);
  ImuSample s;
  s.t_s = t_s;
  s.accel_bias_mps2 = accel_bias_;
  s.gyro_bias_radps = gyro_bias_;
  s.accel_body_mps2 = state.R.transpose() * (accel_world_mps2 - g_world) + accel_bias_ +
                      gaussian(config_.accel_noise_density_mps2_per_sqrt_hz * sqrt_rate);
  s.gyro_body_radps = state.omega + gyro_bias_ + gaussian(config_.gyro_noise_density_radps_per_sqrt_hz * sqrt_rate);
  return s;
}

}  // namespace apace

#include "apace/rt/odometry_source.hpp"

#include <cmath>

namespace apace::rt {

SimulatedOdometrySource::SimulatedOdometrySource(const double start_position_m[3], double start_yaw_rad,
                                                 double position_noise_m, double velocity_noise_mps,
                                                 std::uint64_t seed) noexcept
    : position_m_{start_position_m[0], start_position_m[1], start_position_m[2]},
      yaw_rad_(start_yaw_rad),
      position_noise_m_(position_noise_m),
      velocity_noise_mps_(velocity_noise_mps),
      rng_(seed) {}

void SimulatedOdometrySource::track(const msg::Setpoint& sp) noexcept {
  for (int d = 0; d < 3; ++d) {
    position_m_[d] = sp.position_m[d];
    velocity_mps_[d] = sp.velocity_mps[d];
  }
  yaw_rad_ = sp.yaw_rad;
  yaw_rate_radps_ = sp.yaw_rate_radps;
}

bool SimulatedOdometrySource::estimate(std::uint64_t now_ns, msg::Odometry& out) noexcept {
  out = msg::Odometry{};
  stamp(out.header, msg::kFrameMapEnu, ++seq_, now_ns);
  for (int d = 0; d < 3; ++d) {
    out.position_m[d] = position_m_[d] + (position_noise_m_ > 0 ? position_noise_m_ * rng_.normal() : 0.0);
    out.velocity_mps[d] = velocity_mps_[d] + (velocity_noise_mps_ > 0 ? velocity_noise_mps_ * rng_.normal() : 0.0);
  }
  out.orientation_xyzw[2] = std::sin(0.5 * yaw_rad_);
  out.orientation_xyzw[3] = std::cos(0.5 * yaw_rad_);
  out.angular_velocity_radps[2] = yaw_rate_radps_;
  const double pv = std::max(position_noise_m_ * position_noise_m_, 1e-6);
  const double vv = std::max(velocity_noise_mps_ * velocity_noise_mps_, 1e-6);
  for (int i = 0; i < 6; ++i) out.pose_covariance[7 * i] = i < 3 ? pv : 1e-4;
  for (int i = 0; i < 3; ++i) out.velocity_covariance[4 * i] = vv;
  out.estimator_state = static_cast<std::uint8_t>(msg::EstimatorState::kTracking);
  out.source = static_cast<std::uint8_t>(msg::OdometrySource::kSimulated);
  return true;
}

}  // namespace apace::rt

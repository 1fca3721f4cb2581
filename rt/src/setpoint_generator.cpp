#include "apace/rt/setpoint_generator.hpp"

#include <cmath>

#include "apace/rt/trajectory_sampler.hpp"

namespace apace::rt {

namespace {
double yaw_of(const msg::Odometry& o) noexcept {
  const double x = o.orientation_xyzw[0], y = o.orientation_xyzw[1], z = o.orientation_xyzw[2],
               w = o.orientation_xyzw[3];
  return std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
}
bool age_ok(std::uint64_t now_ns, std::uint64_t stamp_ns, std::int64_t max_age_ns) noexcept {
  if (stamp_ns > now_ns) return true;  // stamped a little after our clock read: fresh
  return static_cast<std::int64_t>(now_ns - stamp_ns) <= max_age_ns;
}
}  // namespace

void SetpointGenerator::set_trajectory(const msg::Trajectory& t) noexcept {
  traj_ = t;
  has_traj_ = true;
}

void SetpointGenerator::set_odometry(const msg::Odometry& o) noexcept {
  odom_ = o;
  has_odom_ = true;
}

void SetpointGenerator::hold(msg::Setpoint& out, msg::SetpointMode mode) noexcept {
  if (!holding_) {
    holding_ = true;
    for (int d = 0; d < 3; ++d) hold_pos_[d] = last_pos_[d];
  }
  for (int d = 0; d < 3; ++d) {
    out.position_m[d] = hold_pos_[d];
    out.velocity_mps[d] = 0.0;
    out.acceleration_mps2[d] = 0.0;
  }
  out.yaw_rad = last_yaw_;
  out.yaw_rate_radps = 0.0;
  out.mode = static_cast<std::uint8_t>(mode);
  for (int d = 0; d < 3; ++d) last_pos_[d] = hold_pos_[d];
}

bool SetpointGenerator::step(std::uint64_t now_ns, msg::Setpoint& out) noexcept {
  if (!has_last_) {
    if (!has_odom_) return false;
    // First setpoint: where the vehicle is.
    for (int d = 0; d < 3; ++d) last_pos_[d] = odom_.position_m[d];
    last_yaw_ = yaw_of(odom_);
    has_last_ = true;
    holding_ = false;
  }
  stamp(out.header, msg::kFrameMapEnu, ++seq_, now_ns);
  out.plan_id = has_traj_ ? traj_.plan_id : 0;

  const bool odom_fresh = has_odom_ && age_ok(now_ns, odom_.header.stamp_ns, limits_.max_odometry_age_ns);
  const bool traj_fresh = has_traj_ && age_ok(now_ns, traj_.header.stamp_ns, limits_.max_trajectory_age_ns);
  if (!has_traj_) {
    reason_ = HoldReason::kNoTrajectory;
    ++counters_.idle;
    hold(out, msg::SetpointMode::kIdle);
    return true;
  }
  if (!traj_fresh || !odom_fresh) {
    reason_ = !traj_fresh ? HoldReason::kStaleTrajectory : HoldReason::kStaleOdometry;
    ++counters_.held_stale;
    hold(out, msg::SetpointMode::kHolding);
    return true;
  }
  const TrajectorySample s = sample_trajectory(traj_, now_ns);
  bool finite = std::isfinite(s.yaw_rad) && std::isfinite(s.yaw_rate_radps);
  double jump2 = 0.0;
  for (int d = 0; d < 3; ++d) {
    finite = finite && std::isfinite(s.position_m[d]) && std::isfinite(s.velocity_mps[d]) &&
             std::isfinite(s.acceleration_mps2[d]);
    const double e = s.position_m[d] - last_pos_[d];
    jump2 += e * e;
  }
  if (!finite) {
    reason_ = HoldReason::kNonFinite;
    ++counters_.held_nonfinite;
    hold(out, msg::SetpointMode::kHolding);
    return true;
  }
  if (jump2 > limits_.max_jump_m * limits_.max_jump_m) {
    reason_ = HoldReason::kJump;
    ++counters_.held_jump;
    hold(out, msg::SetpointMode::kHolding);
    return true;
  }
  holding_ = false;
  reason_ = HoldReason::kNone;
  ++counters_.tracking;
  for (int d = 0; d < 3; ++d) {
    out.position_m[d] = s.position_m[d];
    out.velocity_mps[d] = s.velocity_mps[d];
    out.acceleration_mps2[d] = s.acceleration_mps2[d];
    last_pos_[d] = s.position_m[d];
  }
  out.yaw_rad = s.has_yaw ? s.yaw_rad : last_yaw_;
  out.yaw_rate_radps = s.has_yaw ? s.yaw_rate_radps : 0.0;
  last_yaw_ = out.yaw_rad;
  out.mode = static_cast<std::uint8_t>(msg::SetpointMode::kTracking);
  return true;
}

}  // namespace apace::rt

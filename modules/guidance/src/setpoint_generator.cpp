#include "apace/guidance/setpoint_generator.hpp"

#include <cmath>

#include "apace/guidance/trajectory_sampler.hpp"

namespace apace::guidance {

namespace {
bool age_ok(std::uint64_t now_ns, std::uint64_t stamp_ns, std::int64_t max_age_ns) noexcept {
  if (stamp_ns > now_ns) return true;  // stamped a little after our clock read: fresh
  return static_cast<std::int64_t>(now_ns - stamp_ns) <= max_age_ns;
}
}  // namespace

bool SetpointGenerator::set_trajectory(const TrajectoryView& t) noexcept {
  if (!traj_.assign(t)) return false;
  has_traj_ = true;
  return true;
}

void SetpointGenerator::set_vehicle_state(const VehicleState& s) noexcept {
  odom_ = s;
  has_odom_ = true;
}

// Entering a hold while moving: brake along the trajectory the stream followed when it is
// still the current one and only went stale; else (a jump, a bad sample) on a straight line.
void SetpointGenerator::start_braking() noexcept {
  const bool stale = reason_ == HoldReason::kStaleTrajectory || reason_ == HoldReason::kStaleOdometry;
  if (following_ && stale && has_traj_ && traj_.view().plan_id == followed_plan_id_) {
    braking_.start_along(traj_.view(), followed_t_s_, last_pos_, last_yaw_);
  } else {
    braking_.start_straight(last_pos_, last_vel_, last_yaw_);
  }
}

void SetpointGenerator::hold(Setpoint& out, SetpointMode mode, double dt) noexcept {
  if (!holding_) {
    holding_ = true;
    start_braking();
  }
  following_ = false;
  TrajectorySample b;
  braking_.step(dt, b);
  for (int d = 0; d < 3; ++d) {
    out.position_m[d] = b.position_m[d];
    out.velocity_mps[d] = b.velocity_mps[d];
    out.acceleration_mps2[d] = b.acceleration_mps2[d];
    last_pos_[d] = b.position_m[d], last_vel_[d] = b.velocity_mps[d];
  }
  out.yaw_rad = last_yaw_ = b.yaw_rad;
  out.yaw_rate_radps = b.yaw_rate_radps;
  out.mode = mode;
  rejoining_ = false;
}

bool SetpointGenerator::step(std::uint64_t now_ns, Setpoint& out) noexcept {
  if (!has_last_) {
    if (!has_odom_) return false;
    // First setpoint: where the vehicle is.
    for (int d = 0; d < 3; ++d) last_pos_[d] = odom_.position_m[d], last_vel_[d] = 0.0;
    last_yaw_ = odom_.yaw_rad;
    last_ns_ = now_ns;
    has_last_ = true;
    holding_ = false;
  }
  // Time since the last setpoint; beyond kMaxStepS the last velocity is no guess any more.
  constexpr double kMaxStepS = 0.25;
  const double dt = now_ns > last_ns_ ? std::fmin(static_cast<double>(now_ns - last_ns_) * 1e-9, kMaxStepS) : 0.0;
  last_ns_ = now_ns;
  const TrajectoryView traj = traj_.view();
  out.plan_id = has_traj_ ? traj.plan_id : 0;

  const bool odom_fresh = has_odom_ && age_ok(now_ns, odom_.stamp_ns, limits_.max_odometry_age_ns);
  const bool traj_fresh = has_traj_ && age_ok(now_ns, traj.stamp_ns, limits_.max_trajectory_age_ns);
  if (!has_traj_) {
    reason_ = HoldReason::kNoTrajectory;
    ++counters_.idle;
    hold(out, SetpointMode::kIdle, dt);
    return true;
  }
  if (!traj_fresh || !odom_fresh) {
    reason_ = !traj_fresh ? HoldReason::kStaleTrajectory : HoldReason::kStaleOdometry;
    ++counters_.held_stale;
    hold(out, SetpointMode::kHolding, dt);
    return true;
  }
  const TrajectorySample s = sample_trajectory(traj, now_ns);
  if (!is_finite(s)) {
    reason_ = HoldReason::kNonFinite;
    ++counters_.held_nonfinite;
    hold(out, SetpointMode::kHolding, dt);
    return true;
  }
  follow(s, traj.plan_id, dt, out);
  return true;
}

// The sample is finite and both inputs are fresh: track it, rejoin it, or hold when it is
// beyond max_rejoin_distance_m.
void SetpointGenerator::follow(const TrajectorySample& s, std::uint32_t plan_id, double dt, Setpoint& out) noexcept {
  // Offset of the setpoint stream from the sample: kept while rejoining the same trajectory
  // (so it closes along a fixed direction), else where the last setpoint would be now had it
  // gone on with its trajectory's velocity (the closing is applied below, once).
  double e[3];
  double n2 = 0.0;
  const bool was_rejoining = rejoining_;
  if (rejoining_ && plan_id == rejoin_plan_id_) {
    for (int d = 0; d < 3; ++d) e[d] = offset_[d], n2 += e[d] * e[d];
  } else {
    double step2 = 0.0;  // of the setpoint, were it the sample
    for (int d = 0; d < 3; ++d) {
      e[d] = last_pos_[d] + last_vel_[d] * dt - s.position_m[d];
      n2 += e[d] * e[d];
      step2 += (s.position_m[d] - last_pos_[d]) * (s.position_m[d] - last_pos_[d]);
    }
    if (n2 > limits_.max_rejoin_distance_m * limits_.max_rejoin_distance_m) {
      reason_ = HoldReason::kJump;
      ++counters_.held_jump;
      hold(out, SetpointMode::kHolding, dt);
      return;
    }
    // Tracking (or held) and the step to the sample within max_jump_m: take it. Else rejoin
    // (after skipped periods that is at once back to tracking: the offset is about zero). A
    // rejoin in progress goes on with a new trajectory however close, so it never ends in a step.
    if (!rejoining_ && step2 <= limits_.max_jump_m * limits_.max_jump_m) {
      n2 = 0.0;
    } else {
      rejoining_ = true;
      rejoin_plan_id_ = plan_id;
    }
  }
  const double n = std::sqrt(n2);
  const double close_m = limits_.rejoin_speed_mps * dt;
  holding_ = false;
  braking_.cancel();
  following_ = true;
  followed_plan_id_ = plan_id;
  followed_t_s_ = s.t_s;
  reason_ = HoldReason::kNone;
  if (rejoining_ && n > close_m) {
    const double scale = (n - close_m) / n;
    ++counters_.rejoining;
    if (!was_rejoining) ++counters_.rejoins;
    for (int d = 0; d < 3; ++d) {
      offset_[d] = e[d] * scale;
      out.position_m[d] = s.position_m[d] + offset_[d];
      out.velocity_mps[d] = s.velocity_mps[d] - limits_.rejoin_speed_mps * e[d] / n;
      out.acceleration_mps2[d] = s.acceleration_mps2[d];
    }
    out.mode = SetpointMode::kRejoining;
  } else {
    rejoining_ = false;
    ++counters_.tracking;
    for (int d = 0; d < 3; ++d) {
      out.position_m[d] = s.position_m[d];
      out.velocity_mps[d] = s.velocity_mps[d];
      out.acceleration_mps2[d] = s.acceleration_mps2[d];
    }
    out.mode = SetpointMode::kTracking;
  }
  for (int d = 0; d < 3; ++d) last_pos_[d] = out.position_m[d], last_vel_[d] = s.velocity_mps[d];
  out.yaw_rad = s.has_yaw ? s.yaw_rad : last_yaw_;
  out.yaw_rate_radps = s.has_yaw ? s.yaw_rate_radps : 0.0;
  last_yaw_ = out.yaw_rad;
}

}  // namespace apace::guidance

// Bounded-deceleration stop of the setpoint stream (see braking_stop.hpp).
#include "apace/guidance/braking_stop.hpp"

#include <cmath>

#include "apace/guidance/trajectory_sampler.hpp"

namespace apace::guidance {
namespace {

constexpr double kStandingMps = 1e-3;

double norm3(const double v[3]) noexcept { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

}  // namespace

void BrakingStop::start_along(const TrajectoryView& traj, double t_s, const double position_m[3], double yaw_rad) noexcept {
  if (!traj_.assign(traj)) {  // not well formed: straight on from the stream at rest
    const double still[3] = {0, 0, 0};
    start_straight(position_m, still, yaw_rad);
    return;
  }
  t_s_ = t_s;
  rate_ = 1.0;
  const TrajectorySample s = sample_trajectory_at(traj_.view(), t_s_);
  for (int d = 0; d < 3; ++d) offset_[d] = position_m[d] - s.position_m[d], position_[d] = position_m[d];
  yaw_rad_ = s.has_yaw ? s.yaw_rad : yaw_rad;
  along_ = true;
  moving_ = is_finite(s) && norm3(s.velocity_mps) > kStandingMps;
}

void BrakingStop::start_straight(const double position_m[3], const double velocity_mps[3], double yaw_rad) noexcept {
  for (int d = 0; d < 3; ++d) position_[d] = position_m[d], velocity_[d] = velocity_mps[d];
  yaw_rad_ = yaw_rad;
  along_ = false;
  moving_ = norm3(velocity_) > kStandingMps && std::isfinite(norm3(velocity_));
}

bool BrakingStop::step(double dt_s, TrajectorySample& out) noexcept {
  if (moving_) moving_ = along_ ? step_along(dt_s, out) : step_straight(dt_s, out);
  if (!moving_) stand(out);
  return moving_;
}

void BrakingStop::stand(TrajectorySample& out) noexcept {
  for (int d = 0; d < 3; ++d) out.position_m[d] = position_[d], out.velocity_mps[d] = 0.0, out.acceleration_mps2[d] = 0.0;
  out.yaw_rad = yaw_rad_;
  out.yaw_rate_radps = 0.0;
}

// The trajectory's time advances at rate r; r falls by a·dt/|v| so the speed r·|v| falls by a
// per second. The acceleration feed-forward is d(r·v)/dt = r²·a_traj + r'·v.
bool BrakingStop::step_along(double dt_s, TrajectorySample& out) noexcept {
  const TrajectorySample s0 = sample_trajectory_at(traj_.view(), t_s_);
  const double speed0 = norm3(s0.velocity_mps);
  if (!is_finite(s0) || speed0 <= kStandingMps) return false;
  const double rate = std::fmax(0.0, rate_ - deceleration_mps2_ * dt_s / speed0);
  t_s_ += 0.5 * (rate_ + rate) * dt_s;
  rate_ = rate;
  const TrajectorySample s = sample_trajectory_at(traj_.view(), t_s_);
  if (!is_finite(s)) return false;
  for (int d = 0; d < 3; ++d) position_[d] = s.position_m[d] + offset_[d];
  if (s.has_yaw) yaw_rad_ = s.yaw_rad;
  const double speed = norm3(s.velocity_mps);
  if (rate <= 0.0 || speed <= kStandingMps) return false;
  for (int d = 0; d < 3; ++d) {
    out.position_m[d] = position_[d];
    out.velocity_mps[d] = rate * s.velocity_mps[d];
    out.acceleration_mps2[d] = rate * rate * s.acceleration_mps2[d] - deceleration_mps2_ * s.velocity_mps[d] / speed;
  }
  out.yaw_rad = yaw_rad_;
  out.yaw_rate_radps = s.has_yaw ? rate * s.yaw_rate_radps : 0.0;
  return true;
}

bool BrakingStop::step_straight(double dt_s, TrajectorySample& out) noexcept {
  const double speed = norm3(velocity_);
  const double next = std::fmax(0.0, speed - deceleration_mps2_ * dt_s);
  const double scale = next / speed;
  for (int d = 0; d < 3; ++d) {
    const double v = velocity_[d] * scale;
    position_[d] += 0.5 * (velocity_[d] + v) * dt_s;
    out.acceleration_mps2[d] = -deceleration_mps2_ * velocity_[d] / speed;
    velocity_[d] = v;
    out.position_m[d] = position_[d];
    out.velocity_mps[d] = v;
  }
  out.yaw_rad = yaw_rad_;
  out.yaw_rate_radps = 0.0;
  return next > 0.0;
}

}  // namespace apace::guidance

#pragma once
// How apace-setpoint stops a moving setpoint stream when it must hold: the stream decelerates
// at a bounded rate until it stands, then holds that point (the setpoint's velocity never
// steps to zero, which would make the autopilot brake as hard as it can and pitch the camera
// away from its features). Along the trajectory it was following when that is known (the
// path the planner validated, time-scaled to a falling speed), else on a straight line in the
// last velocity's direction. The trajectory is copied into a fixed-size member: no allocation.
#include <cstdint>

#include "apace/guidance/trajectory_sampler.hpp"
#include "apace/guidance/trajectory_view.hpp"

namespace apace::guidance {

class BrakingStop {
 public:
  explicit BrakingStop(double deceleration_mps2) noexcept : deceleration_mps2_(deceleration_mps2) {}

  // Along `traj` from t_s after its start; the setpoint stream was at position_m (the sample
  // plus an offset, kept while braking). traj as sample_trajectory() takes it; one that is not
  // well_formed stands at position_m.
  void start_along(const TrajectoryView& traj, double t_s, const double position_m[3], double yaw_rad) noexcept;
  // On the straight line from position_m along velocity_mps.
  void start_straight(const double position_m[3], const double velocity_mps[3], double yaw_rad) noexcept;
  // The setpoint dt_s later. Returns false once the stream stands (out: the stop point at
  // rest), and from then on; a non-finite sample also ends the braking at the last point.
  // Of `out`, the kinematics and yaw are set (has_yaw, t_s and finished are left alone).
  bool step(double dt_s, TrajectorySample& out) noexcept;
  bool moving() const noexcept { return moving_; }
  void cancel() noexcept { moving_ = false; }

 private:
  bool step_along(double dt_s, TrajectorySample& out) noexcept;
  bool step_straight(double dt_s, TrajectorySample& out) noexcept;
  void stand(TrajectorySample& out) noexcept;

  double deceleration_mps2_;
  bool moving_ = false;
  bool along_ = false;
  TrajectoryBuffer traj_;
  double t_s_ = 0.0;       // along: time on the trajectory
  double rate_ = 1.0;      // along: trajectory seconds per second, falling to 0
  double offset_[3] = {0, 0, 0};
  double position_[3] = {0, 0, 0};  // the last emitted point
  double velocity_[3] = {0, 0, 0};  // straight: the current velocity
  double yaw_rad_ = 0.0;
};

}  // namespace apace::guidance

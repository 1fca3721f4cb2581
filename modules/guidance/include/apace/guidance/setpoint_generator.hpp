#pragma once
// What apace-setpoint does each period, without DDS: keeps the latest valid trajectory and
// vehicle state (copied into fixed-size members) and samples the trajectory at `now`.
// - Tracking: the sample, when it is within max_jump_m of where the last setpoint stream is
//   now (the last setpoint moved on by its velocity over the elapsed time).
// - Rejoining: a sample further away than that, but within max_rejoin_distance_m, is joined
//   along the straight line: the emitted position is the sample plus an offset that keeps its
//   direction and shrinks by rejoin_speed_mps (velocity feed-forward: the sample's plus the
//   closing velocity, which is the exact rate of change of the emitted position); once the
//   offset is within one closing step it tracks the sample exactly again. A step between
//   consecutive setpoints is then at most (|v_sample| + rejoin_speed_mps)·dt.
// - Holding: the trajectory or the odometry is older than its limit, a sample is non-finite,
//   or a trajectory starts further than max_rejoin_distance_m away (a straight line that long
//   is not collision-checked). A moving stream first brakes at hold_deceleration_mps2 (along
//   the trajectory it followed when that only went stale, else straight on; BrakingStop),
//   then holds the point where it stands with zero velocity.
// Never emits NaN; never allocates.
#include <cstdint>

#include "apace/guidance/braking_stop.hpp"
#include "apace/guidance/trajectory_view.hpp"
#include "apace/guidance/vehicle_state.hpp"

namespace apace::guidance {

// The numbers of the Setpoint_ message's mode (rt/ checks that they agree).
enum class SetpointMode : std::uint8_t { kTracking = 0, kHolding = 1, kIdle = 2, kRejoining = 3 };

// The setpoint for the autopilot, in the map frame (ENU).
struct Setpoint {
  std::uint32_t plan_id = 0;  // trajectory it was sampled from (0: none)
  SetpointMode mode = SetpointMode::kIdle;
  double position_m[3] = {0, 0, 0};
  double velocity_mps[3] = {0, 0, 0};
  double acceleration_mps2[3] = {0, 0, 0};
  double yaw_rad = 0.0;
  double yaw_rate_radps = 0.0;
};

struct SetpointLimits {
  std::int64_t max_trajectory_age_ns = 1'000'000'000;  // since the trajectory's header stamp
  std::int64_t max_odometry_age_ns = 200'000'000;
  double max_jump_m = 0.5;              // largest discontinuity stepped over between setpoints
  double rejoin_speed_mps = 1.0;        // closing speed towards a farther trajectory
  double max_rejoin_distance_m = 1.5;   // farther than this: hold
  double hold_deceleration_mps2 = 3.0;  // a hold brakes the moving stream this hard, then stands
};

struct SetpointCounters {
  std::uint64_t tracking = 0;
  std::uint64_t rejoining = 0;      // closing in on a trajectory further than max_jump_m
  std::uint64_t rejoins = 0;        // rejoins started
  std::uint64_t held_stale = 0;     // trajectory or odometry too old (or missing)
  std::uint64_t held_jump = 0;      // trajectory further than max_rejoin_distance_m
  std::uint64_t held_nonfinite = 0;
  std::uint64_t idle = 0;           // no trajectory yet: the odometry position
};

enum class HoldReason : std::uint8_t { kNone, kNoTrajectory, kStaleTrajectory, kStaleOdometry, kJump, kNonFinite };

class SetpointGenerator {
 public:
  explicit SetpointGenerator(const SetpointLimits& limits) noexcept
      : limits_(limits), braking_(limits.hold_deceleration_mps2) {}

  // Both expect checked input (finite numbers). A trajectory that is not well_formed is
  // refused (false) and the last one kept.
  bool set_trajectory(const TrajectoryView& t) noexcept;
  void set_vehicle_state(const VehicleState& s) noexcept;

  // Computes the setpoint for now_ns into `out`. Returns false when nothing can be emitted yet
  // (no vehicle state and no setpoint so far): the caller publishes nothing.
  bool step(std::uint64_t now_ns, Setpoint& out) noexcept;

  HoldReason last_reason() const noexcept { return reason_; }
  const SetpointCounters& counters() const noexcept { return counters_; }
  bool has_trajectory() const noexcept { return has_traj_; }
  bool rejoining() const noexcept { return rejoining_; }

 private:
  void hold(Setpoint& out, SetpointMode mode, double dt) noexcept;
  void follow(const TrajectorySample& s, std::uint32_t plan_id, double dt, Setpoint& out) noexcept;
  void start_braking() noexcept;

  SetpointLimits limits_;
  TrajectoryBuffer traj_;
  VehicleState odom_{};
  bool has_traj_ = false;
  bool has_odom_ = false;
  bool has_last_ = false;  // a setpoint was emitted
  double last_pos_[3] = {0, 0, 0};
  double last_vel_[3] = {0, 0, 0};  // of the sample the last setpoint followed (0 when holding)
  double last_yaw_ = 0.0;
  std::uint64_t last_ns_ = 0;
  bool holding_ = false;
  BrakingStop braking_;
  bool following_ = false;  // the last setpoint sampled traj_ (tracking or rejoining)
  std::uint32_t followed_plan_id_ = 0;
  double followed_t_s_ = 0.0;  // that sample's time on the trajectory
  bool rejoining_ = false;
  double offset_[3] = {0, 0, 0};  // emitted position minus the sample, while rejoining
  std::uint32_t rejoin_plan_id_ = 0;
  HoldReason reason_ = HoldReason::kNoTrajectory;
  SetpointCounters counters_;
};

}  // namespace apace::guidance

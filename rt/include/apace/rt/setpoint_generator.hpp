#pragma once
// What apace-setpoint does each period, without DDS: keeps the latest valid trajectory and
// odometry (copied into fixed-size members), samples the trajectory at `now`, and holds
// the last emitted position with zero velocity when the trajectory or the odometry is older
// than its limit, when a sample is non-finite, or when it would jump further than
// max_jump_m from the last emitted position. Never emits NaN; never allocates.
#include <cstdint>

#include "apace/rt/messages.hpp"

namespace apace::rt {

struct SetpointLimits {
  std::int64_t max_trajectory_age_ns = 1'000'000'000;  // since the trajectory's header stamp
  std::int64_t max_odometry_age_ns = 200'000'000;
  double max_jump_m = 0.5;  // between consecutive setpoints
};

struct SetpointCounters {
  std::uint64_t tracking = 0;
  std::uint64_t held_stale = 0;     // trajectory or odometry too old (or missing)
  std::uint64_t held_jump = 0;      // sample further than max_jump_m from the last setpoint
  std::uint64_t held_nonfinite = 0;
  std::uint64_t idle = 0;           // no trajectory yet: the odometry position
};

enum class HoldReason : std::uint8_t { kNone, kNoTrajectory, kStaleTrajectory, kStaleOdometry, kJump, kNonFinite };

class SetpointGenerator {
 public:
  explicit SetpointGenerator(const SetpointLimits& limits) noexcept : limits_(limits) {}

  // Both expect samples that passed check().
  void set_trajectory(const msg::Trajectory& t) noexcept;
  void set_odometry(const msg::Odometry& o) noexcept;

  // Computes the setpoint for now_ns into `out` (header stamped with now_ns and the next
  // sequence number). Returns false when nothing can be emitted yet (no odometry and no
  // setpoint so far): the caller publishes nothing.
  bool step(std::uint64_t now_ns, msg::Setpoint& out) noexcept;

  HoldReason last_reason() const noexcept { return reason_; }
  const SetpointCounters& counters() const noexcept { return counters_; }
  bool has_trajectory() const noexcept { return has_traj_; }

 private:
  void hold(msg::Setpoint& out, msg::SetpointMode mode) noexcept;

  SetpointLimits limits_;
  msg::Trajectory traj_{};
  msg::Odometry odom_{};
  bool has_traj_ = false;
  bool has_odom_ = false;
  bool has_last_ = false;  // a setpoint was emitted
  double last_pos_[3] = {0, 0, 0};
  double last_yaw_ = 0.0;
  bool holding_ = false;
  double hold_pos_[3] = {0, 0, 0};
  std::uint64_t seq_ = 0;
  HoldReason reason_ = HoldReason::kNoTrajectory;
  SetpointCounters counters_;
};

}  // namespace apace::rt

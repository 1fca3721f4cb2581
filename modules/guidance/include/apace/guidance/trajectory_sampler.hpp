#pragma once
// Samples a trajectory (trajectory_view.hpp) at an absolute CLOCK_MONOTONIC time, straight
// from its arrays: no allocation, no copies into dynamic matrices.
#include <cstdint>

#include "apace/guidance/trajectory_view.hpp"

namespace apace::guidance {

struct TrajectorySample {
  double position_m[3] = {0, 0, 0};
  double velocity_mps[3] = {0, 0, 0};
  double acceleration_mps2[3] = {0, 0, 0};
  double yaw_rad = 0.0;
  double yaw_rate_radps = 0.0;
  bool has_yaw = false;
  double t_s = 0.0;          // time since the trajectory's start, clamped to [0, duration]
  bool finished = false;     // now is past the end
};

double trajectory_duration_s(const TrajectoryView& m) noexcept;
// Every number of the sample is finite (a trajectory that slipped past check() with a NaN).
bool is_finite(const TrajectorySample& s) noexcept;
// m must be well_formed with finite numbers (a received message that passed check()). Before the start the start state is returned; after the end
// the end position with zero velocity and acceleration.
TrajectorySample sample_trajectory(const TrajectoryView& m, std::uint64_t now_ns) noexcept;
// The same at time t_s after the trajectory's start.
TrajectorySample sample_trajectory_at(const TrajectoryView& m, double t_s) noexcept;

}  // namespace apace::guidance

#pragma once
// apace-planner's start state for the next plan. With a current trajectory the odometry is
// compared with it at the odometry's own stamp (the estimate's latency is no deviation):
// - within max_start_deviation_m: the trajectory's state at t0 (consecutive plans join);
// - beyond: a restart, that trajectory state shifted by the deviation (the measured position;
//   the trajectory's velocity, acceleration and yaw, which are feasible and commanded, where
//   the VO's velocity is noisy). apace-setpoint rejoins the new trajectory, about the
//   deviation away from its setpoints.
// Without a trajectory: the odometry (position, velocity, yaw; zero acceleration).
#include <cstdint>

#include "apace/planner/planner.hpp"
#include "apace/guidance/trajectory_view.hpp"
#include "apace/guidance/vehicle_state.hpp"

namespace apace::guidance {

struct PlanStart {
  bool restart = false;      // beyond max_start_deviation_m
  double deviation_m = 0.0;  // odometry vs the current trajectory at the odometry's stamp (0 without one)
};

// Fills req.start, req.start_yaw_rad and req.start_yaw_rate_radps. `current` may be null.
PlanStart plan_start(const TrajectoryView* current, const VehicleState& odom, std::uint64_t t0_ns,
                     double max_start_deviation_m, PlanRequest& req) noexcept;

}  // namespace apace::guidance

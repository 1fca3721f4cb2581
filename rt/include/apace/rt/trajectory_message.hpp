#pragma once
// Conversion between the planner's Trajectory (modules/planner) and the Trajectory_ message.
#include <cstdint>

#include "apace/core/error.hpp"
#include "apace/planner/trajectory.hpp"
#include "apace/rt/messages.hpp"

namespace apace::rt {

// Fills everything but the header. kCapacityExceeded when the spline has more than
// MAX_CONTROL_POINTS; kInvalidArgument for an empty spline. A yaw spline whose control-point
// count differs from the position's is left out (num_yaw_points = 0).
Status to_message(const Trajectory& traj, std::uint64_t start_time_ns, std::uint32_t plan_id, std::uint32_t goal_id,
                  msg::Trajectory& out);

// A trajectory that stays at position_m with yaw_rad (4 equal control points, one knot span).
void hold_trajectory(const double position_m[3], double yaw_rad, std::uint64_t start_time_ns, std::uint32_t plan_id,
                     std::uint32_t goal_id, msg::Trajectory& out) noexcept;

}  // namespace apace::rt

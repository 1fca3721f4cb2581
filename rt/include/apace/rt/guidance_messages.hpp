#pragma once
// Messages to and from modules/guidance's plain types: the only place rt/ touches the flight
// logic's inputs and outputs. Views alias the message (no copy); nothing allocates.
#include <cstdint>

#include "apace/guidance/flight_state.hpp"
#include "apace/guidance/setpoint_generator.hpp"
#include "apace/guidance/trajectory_view.hpp"
#include "apace/guidance/vehicle_state.hpp"
#include "apace/rt/messages.hpp"

namespace apace::rt {

static_assert(guidance::kMaxControlPoints == msg::kMaxControlPoints, "guidance and Trajectory_ capacities differ");

// The view reads m's arrays: it is valid while m is.
guidance::TrajectoryView view_of(const msg::Trajectory& m) noexcept;
guidance::VehicleState vehicle_state_of(const msg::Odometry& o) noexcept;
// Stamps the header (map frame, seq, now_ns) and copies the rest.
void to_message(const guidance::Setpoint& s, std::uint64_t seq, std::uint64_t now_ns, msg::Setpoint& out) noexcept;
// Goal_.command (GoalCommand) as the state machine's command; an unknown value is kNone.
guidance::GoalCommandInput command_input(std::uint8_t goal_command) noexcept;

}  // namespace apace::rt

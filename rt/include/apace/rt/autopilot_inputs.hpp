#pragma once
// rt/apace/autopilot/status (published by apace-setpoint from its autopilot link) into the
// flight state machine's autopilot inputs: the one mapping, for whichever process runs the
// state machine. No allocation.
//  - autopilot_heartbeat_ns: when the autopilot was last heard (0: never). It stops moving
//    when the link is lost, so FlightLimits::link_timeout_ns applies.
//  - armed / offboard: only what the autopilot reported (state_known: PX4 vehicle_status);
//    over Cyphal (heartbeat only) they stay false, so the machine never leaves idle on it.
//  - landed is not reported by either link yet and is left as the caller has it.
#include "apace/guidance/flight_state.hpp"
#include "apace/rt/messages.hpp"

namespace apace::rt {

inline void apply_autopilot_status(const msg::AutopilotStatus& s, guidance::FlightInputs& in) noexcept {
  in.autopilot_heartbeat_ns = s.last_heard_ns;
  in.armed = s.state_known && s.armed;
  in.offboard = s.state_known && s.offboard;
}

}  // namespace apace::rt

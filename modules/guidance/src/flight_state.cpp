#include "apace/guidance/flight_state.hpp"

namespace apace::guidance {

std::string_view state_name(FlightState s) noexcept {
  switch (s) {
    case FlightState::kIdle: return "idle";
    case FlightState::kReady: return "ready";
    case FlightState::kOffboard: return "offboard";
    case FlightState::kTracking: return "tracking";
    case FlightState::kHold: return "hold";
    case FlightState::kLand: return "land";
  }
  return "?";
}

std::string_view reason_name(TransitionReason r) noexcept {
  switch (r) {
    case TransitionReason::kNone: return "none";
    case TransitionReason::kPreflightOk: return "preflight_ok";
    case TransitionReason::kOffboardEngaged: return "offboard_engaged";
    case TransitionReason::kGoal: return "goal";
    case TransitionReason::kGoalReached: return "goal_reached";
    case TransitionReason::kHoldCommand: return "hold_command";
    case TransitionReason::kLandCommand: return "land_command";
    case TransitionReason::kPlannerFailure: return "planner_failure";
    case TransitionReason::kEstimatorLost: return "estimator_lost";
    case TransitionReason::kLinkLost: return "link_lost";
    case TransitionReason::kOffboardLost: return "offboard_lost";
    case TransitionReason::kDisarmed: return "disarmed";
    case TransitionReason::kLanded: return "landed";
  }
  return "?";
}

namespace {
bool fresh(std::uint64_t now, std::uint64_t stamp, std::int64_t limit) noexcept {
  if (stamp == 0) return false;
  if (stamp >= now) return true;
  return static_cast<std::int64_t>(now - stamp) <= limit;
}
}  // namespace

Transition FlightStateMachine::go(FlightState to, TransitionReason why) noexcept {
  Transition t{state_, to, why};
  state_ = to;
  ++transitions_;
  return t;
}

Transition FlightStateMachine::update(const FlightInputs& in, std::uint64_t now_ns) noexcept {
  const bool link_ok = fresh(now_ns, in.autopilot_heartbeat_ns, limits_.link_timeout_ns);
  const bool estimator_ok = in.estimator_tracking && fresh(now_ns, in.odometry_stamp_ns, limits_.estimator_timeout_ns);
  const bool airborne = state_ == FlightState::kOffboard || state_ == FlightState::kTracking ||
                        state_ == FlightState::kHold;
  if (estimator_ok) estimator_lost_since_ns_ = 0;
  else if (estimator_lost_since_ns_ == 0) estimator_lost_since_ns_ = now_ns;
  switch (state_) {
    case FlightState::kIdle:
      if (link_ok && estimator_ok && in.armed) return go(FlightState::kReady, TransitionReason::kPreflightOk);
      return {};
    case FlightState::kReady:
      if (!link_ok) return go(FlightState::kIdle, TransitionReason::kLinkLost);
      if (!estimator_ok) return go(FlightState::kIdle, TransitionReason::kEstimatorLost);
      if (!in.armed) return go(FlightState::kIdle, TransitionReason::kDisarmed);
      if (in.offboard) return go(FlightState::kOffboard, TransitionReason::kOffboardEngaged);
      return {};
    case FlightState::kLand:
      pending_goal_ = false;
      if (link_ok && in.landed && !in.armed) return go(FlightState::kIdle, TransitionReason::kLanded);
      return {};
    default:
      break;
  }
  // Airborne: failsafes first, in order of severity.
  if (airborne) {
    if (!link_ok) return go(FlightState::kLand, TransitionReason::kLinkLost);
    if (!in.armed) return go(FlightState::kIdle, TransitionReason::kDisarmed);
    if (!in.offboard) return go(FlightState::kIdle, TransitionReason::kOffboardLost);
    if (!estimator_ok) {
      // Hold first (a visual estimator recovers when texture returns); land when it does not.
      if (state_ != FlightState::kHold) return go(FlightState::kHold, TransitionReason::kEstimatorLost);
      if (now_ns - estimator_lost_since_ns_ >= static_cast<std::uint64_t>(limits_.estimator_land_timeout_ns))
        return go(FlightState::kLand, TransitionReason::kEstimatorLost);
    }
    if (in.command == GoalCommandInput::kLand) return go(FlightState::kLand, TransitionReason::kLandCommand);
  }
  if (in.command == GoalCommandInput::kFlyTo) pending_goal_ = true;
  if (in.command == GoalCommandInput::kHold || in.command == GoalCommandInput::kLand) pending_goal_ = false;
  switch (state_) {
    case FlightState::kOffboard:
    case FlightState::kHold:
      // A goal waits here until the planner has a valid trajectory for it.
      if (pending_goal_ && in.trajectory_valid && estimator_ok) {
        pending_goal_ = false;
        return go(FlightState::kTracking, TransitionReason::kGoal);
      }
      return {};
    case FlightState::kTracking:
      if (in.command == GoalCommandInput::kHold) return go(FlightState::kHold, TransitionReason::kHoldCommand);
      if (!fresh(now_ns, in.last_valid_trajectory_ns, limits_.planner_timeout_ns))
        return go(FlightState::kHold, TransitionReason::kPlannerFailure);
      if (in.at_goal) return go(FlightState::kHold, TransitionReason::kGoalReached);
      return {};
    default:
      return {};
  }
}

}  // namespace apace::guidance

#pragma once
// apace-planner's decision of when to plan and what to fly, as pure functions of the flight
// state and the goal (no DDS, no clock): plan_timing() says whether this iteration acts, and
// plan_action(), once the start state is known (plan_start.hpp), whether it plans to the goal
// or flies a hold.
// - A fly-to goal is planned in tracking, and in offboard / hold while the state machine holds
//   it pending and the estimator tracks (a valid plan then moves the machine to tracking).
// - Hold and land (failsafe or command) fly a hold trajectory, made anew when the state it was
//   made for changes.
// - Idle, ready, and offboard without a pending goal plan nothing: a changed goal is only
//   acknowledged and waits.
// - Otherwise it acts on a changed goal, a changed hold, or when the replan period is due.
#include <cstdint>

#include "apace/guidance/flight_state.hpp"
#include "apace/planner/planner.hpp"

namespace apace::guidance {

struct PlanInputs {
  FlightState state = FlightState::kIdle;
  bool goal_pending = false;  // FlightStateMachine::goal_pending()
  bool estimator_ok = false;  // tracking odometry within the estimator timeout
  GoalCommandInput command = GoalCommandInput::kFlyTo;  // of the latest goal
  bool goal_changed = false;    // its id or command was not acted on yet
  bool hold_published = false;  // the current trajectory is a hold, made for hold_for
  FlightState hold_for = FlightState::kIdle;
  bool replan_due = false;  // the replan period has passed since the last action
};

struct PlanTiming {
  bool may_plan = false;      // false: nothing is flown in this state
  bool act = false;           // plan or hold in this iteration
  bool acknowledge = false;   // !may_plan and the goal changed: report it (status) and wait
  bool holding = false;       // the state flies a hold, whatever the command
  bool hold_changed = false;  // holding, and no hold was made for this state yet
};

PlanTiming plan_timing(const PlanInputs& in) noexcept;

enum class PlanAction : std::uint8_t {
  kPlan,      // plan to the goal from the start state
  kNewHold,   // a new hold trajectory where the setpoints are
  kKeepHold,  // re-send the current hold (a heartbeat)
};

// For an iteration that acts. at_goal: the start state is at the goal (at_goal() below).
PlanAction plan_action(const PlanInputs& in, const PlanTiming& t, bool at_goal, bool have_current) noexcept;

// The start state is within goal_tolerance_m of the goal and slower than 0.1 m/s.
bool at_goal(const PlanRequest& req, double goal_tolerance_m) noexcept;

}  // namespace apace::guidance

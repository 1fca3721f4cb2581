#include "apace/guidance/plan_decision.hpp"

namespace apace::guidance {

PlanTiming plan_timing(const PlanInputs& in) noexcept {
  const FlightState fs = in.state;
  const bool fly_to = in.command == GoalCommandInput::kFlyTo;
  const bool plan_goal =
      fly_to && (fs == FlightState::kTracking ||
                 ((fs == FlightState::kOffboard || fs == FlightState::kHold) && in.goal_pending && in.estimator_ok));
  PlanTiming t;
  t.holding = fs == FlightState::kLand || (fs == FlightState::kHold && !plan_goal);
  t.may_plan = fs == FlightState::kTracking || fs == FlightState::kHold || fs == FlightState::kLand ||
               (fs == FlightState::kOffboard && (plan_goal || !fly_to));
  t.hold_changed = t.holding && (!in.hold_published || in.hold_for != fs);
  if (!t.may_plan) {
    t.acknowledge = in.goal_changed;
    return t;
  }
  t.act = in.goal_changed || t.hold_changed || in.replan_due;
  return t;
}

PlanAction plan_action(const PlanInputs& in, const PlanTiming& t, bool at_goal, bool have_current) noexcept {
  if (in.command == GoalCommandInput::kFlyTo && !at_goal && !t.holding) return PlanAction::kPlan;
  return in.goal_changed || t.hold_changed || !have_current ? PlanAction::kNewHold : PlanAction::kKeepHold;
}

bool at_goal(const PlanRequest& req, double goal_tolerance_m) noexcept {
  return (req.start.position_m - req.goal_m).norm() < goal_tolerance_m && req.start.velocity_mps.norm() < 0.1;
}

}  // namespace apace::guidance

// modules/guidance plan_timing / plan_action: apace-planner's decision of when to plan and
// what to fly, state by state. A fly-to goal is planned in tracking, and in offboard / hold
// only while pending with a tracking estimator; hold and land fly a hold, made anew when the
// state changes; idle, ready and offboard without a pending goal only acknowledge a changed
// goal; otherwise an unchanged goal waits for the replan period.
#include <gtest/gtest.h>

#include "apace/guidance/plan_decision.hpp"

namespace apace::guidance {
namespace {

PlanInputs fly_to(FlightState s) {
  PlanInputs in;
  in.state = s;
  in.command = GoalCommandInput::kFlyTo;
  in.estimator_ok = true;
  return in;
}

TEST(PlanDecision, IdleAndReadyOnlyAcknowledgeAChangedGoal) {
  for (FlightState s : {FlightState::kIdle, FlightState::kReady}) {
    for (GoalCommandInput c : {GoalCommandInput::kFlyTo, GoalCommandInput::kHold, GoalCommandInput::kLand}) {
      PlanInputs in = fly_to(s);
      in.command = c;
      in.goal_pending = true;
      in.replan_due = true;
      PlanTiming t = plan_timing(in);
      EXPECT_FALSE(t.may_plan);
      EXPECT_FALSE(t.act);
      EXPECT_FALSE(t.acknowledge) << "nothing changed";
      in.goal_changed = true;
      t = plan_timing(in);
      EXPECT_FALSE(t.act);
      EXPECT_TRUE(t.acknowledge);
    }
  }
}

TEST(PlanDecision, TrackingPlansOnAChangedGoalOrWhenTheReplanIsDue) {
  PlanInputs in = fly_to(FlightState::kTracking);
  in.estimator_ok = false;  // tracking plans regardless (the state machine handles the loss)
  PlanTiming t = plan_timing(in);
  EXPECT_TRUE(t.may_plan);
  EXPECT_FALSE(t.act);
  EXPECT_FALSE(t.holding);
  in.replan_due = true;
  t = plan_timing(in);
  EXPECT_TRUE(t.act);
  EXPECT_EQ(plan_action(in, t, false, true), PlanAction::kPlan);
  in.replan_due = false;
  in.goal_changed = true;
  t = plan_timing(in);
  EXPECT_TRUE(t.act);
  EXPECT_EQ(plan_action(in, t, false, false), PlanAction::kPlan);
}

TEST(PlanDecision, OffboardAndHoldPlanAPendingGoalOnlyWithATrackingEstimator) {
  for (FlightState s : {FlightState::kOffboard, FlightState::kHold}) {
    PlanInputs in = fly_to(s);
    in.goal_pending = true;
    in.goal_changed = true;
    in.hold_published = true;
    in.hold_for = s;
    PlanTiming t = plan_timing(in);
    EXPECT_TRUE(t.act);
    EXPECT_FALSE(t.holding);
    EXPECT_EQ(plan_action(in, t, false, true), PlanAction::kPlan);
    in.estimator_ok = false;
    t = plan_timing(in);
    if (s == FlightState::kOffboard) {
      EXPECT_FALSE(t.may_plan);
      EXPECT_TRUE(t.acknowledge);
    } else {  // hold without an estimator: keeps flying its hold
      EXPECT_TRUE(t.holding);
      EXPECT_TRUE(t.act);
      EXPECT_EQ(plan_action(in, t, false, true), PlanAction::kNewHold) << "the goal changed";
    }
    in.estimator_ok = true;
    in.goal_pending = false;
    t = plan_timing(in);
    EXPECT_EQ(t.may_plan, s == FlightState::kHold);
  }
}

TEST(PlanDecision, HoldAndLandMakeAHoldOncePerStateThenResendIt) {
  for (FlightState s : {FlightState::kHold, FlightState::kLand}) {
    PlanInputs in = fly_to(s);
    in.hold_published = true;
    in.hold_for = FlightState::kTracking;  // made for another state
    PlanTiming t = plan_timing(in);
    EXPECT_TRUE(t.holding);
    EXPECT_TRUE(t.hold_changed);
    EXPECT_TRUE(t.act);
    EXPECT_EQ(plan_action(in, t, false, true), PlanAction::kNewHold);
    in.hold_for = s;
    t = plan_timing(in);
    EXPECT_FALSE(t.hold_changed);
    EXPECT_FALSE(t.act) << "not due";
    in.replan_due = true;
    t = plan_timing(in);
    EXPECT_TRUE(t.act);
    EXPECT_EQ(plan_action(in, t, false, true), PlanAction::kKeepHold);
    EXPECT_EQ(plan_action(in, t, false, false), PlanAction::kNewHold) << "no trajectory to re-send";
  }
}

TEST(PlanDecision, HoldOrLandCommandsAndAnArrivedGoalHold) {
  PlanInputs in = fly_to(FlightState::kOffboard);
  in.command = GoalCommandInput::kHold;
  in.goal_changed = true;
  PlanTiming t = plan_timing(in);
  EXPECT_TRUE(t.may_plan) << "offboard flies a hold command";
  EXPECT_TRUE(t.act);
  EXPECT_EQ(plan_action(in, t, false, true), PlanAction::kNewHold);
  in.command = GoalCommandInput::kLand;
  in.state = FlightState::kTracking;
  t = plan_timing(in);
  EXPECT_EQ(plan_action(in, t, false, true), PlanAction::kNewHold);
  in.goal_changed = false;
  in.replan_due = true;
  t = plan_timing(in);
  EXPECT_EQ(plan_action(in, t, false, true), PlanAction::kKeepHold);
  in.command = GoalCommandInput::kFlyTo;
  EXPECT_EQ(plan_action(in, t, true, true), PlanAction::kKeepHold) << "at the goal";
  EXPECT_EQ(plan_action(in, t, false, true), PlanAction::kPlan);
}

TEST(PlanDecision, AtGoalNeedsPositionAndRest) {
  PlanRequest req;
  req.goal_m = Eigen::Vector3d(1.0, 2.0, 1.0);
  req.start.position_m = Eigen::Vector3d(1.1, 2.0, 1.0);
  req.start.velocity_mps = Eigen::Vector3d(0.05, 0.0, 0.0);
  EXPECT_TRUE(at_goal(req, 0.2));
  EXPECT_FALSE(at_goal(req, 0.05));
  req.start.velocity_mps = Eigen::Vector3d(0.0, 0.2, 0.0);
  EXPECT_FALSE(at_goal(req, 0.2));
}

}  // namespace
}  // namespace apace::guidance

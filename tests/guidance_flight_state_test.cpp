// modules/guidance flight state machine: the nominal flight and every failsafe, each with its reason.
#include <gtest/gtest.h>

#include "apace/guidance/flight_state.hpp"

namespace apace::guidance {
namespace {

constexpr std::uint64_t kMs = 1'000'000ull;

struct Sim {
  FlightStateMachine fsm;
  FlightInputs in;
  std::uint64_t now = 1000 * kMs;
  // Healthy inputs at `now`.
  void healthy() {
    in.autopilot_heartbeat_ns = now;
    in.odometry_stamp_ns = now;
    in.estimator_tracking = true;
  }
  Transition step(std::uint64_t dt_ms = 10) {
    now += dt_ms * kMs;
    const Transition t = fsm.update(in, now);
    in.command = GoalCommandInput::kNone;  // commands are edges
    return t;
  }
  // Drives to tracking.
  void to_tracking() {
    healthy();
    in.armed = true;
    in.landed = false;
    ASSERT_EQ(step().reason, TransitionReason::kPreflightOk);
    in.offboard = true;
    healthy();
    ASSERT_EQ(step().reason, TransitionReason::kOffboardEngaged);
    in.command = GoalCommandInput::kFlyTo;
    healthy();
    EXPECT_FALSE(step().changed());  // no trajectory yet: the goal waits
    EXPECT_TRUE(fsm.goal_pending());
    in.trajectory_valid = true;
    in.last_valid_trajectory_ns = now;
    healthy();
    const Transition t = step();
    ASSERT_EQ(t.reason, TransitionReason::kGoal);
    ASSERT_EQ(fsm.state(), FlightState::kTracking);
  }
};

TEST(FlightState, NominalFlight) {
  Sim s;
  EXPECT_EQ(s.fsm.state(), FlightState::kIdle);
  EXPECT_FALSE(s.step().changed());  // no link, no estimator
  s.to_tracking();
  s.in.at_goal = true;
  s.healthy();
  s.in.last_valid_trajectory_ns = s.now;
  Transition t = s.step();
  EXPECT_EQ(t.from, FlightState::kTracking);
  EXPECT_EQ(t.to, FlightState::kHold);
  EXPECT_EQ(t.reason, TransitionReason::kGoalReached);
  s.in.at_goal = false;
  s.in.command = GoalCommandInput::kFlyTo;
  s.healthy();
  EXPECT_EQ(s.step().reason, TransitionReason::kGoal);
  s.in.command = GoalCommandInput::kLand;
  s.healthy();
  EXPECT_EQ(s.step().reason, TransitionReason::kLandCommand);
  EXPECT_EQ(s.fsm.state(), FlightState::kLand);
  s.healthy();
  EXPECT_FALSE(s.step().changed());  // still in the air
  s.in.landed = true;
  s.in.armed = false;
  s.healthy();
  t = s.step();
  EXPECT_EQ(t.reason, TransitionReason::kLanded);
  EXPECT_EQ(s.fsm.state(), FlightState::kIdle);
  EXPECT_EQ(reason_name(t.reason), "landed");
  EXPECT_EQ(state_name(t.from), "land");
}

TEST(FlightState, HoldCommandAndPlannerFailureHold) {
  Sim s;
  s.to_tracking();
  s.in.command = GoalCommandInput::kHold;
  s.healthy();
  EXPECT_EQ(s.step().reason, TransitionReason::kHoldCommand);
  s.in.command = GoalCommandInput::kFlyTo;
  s.healthy();
  s.in.last_valid_trajectory_ns = s.now;
  EXPECT_EQ(s.step().reason, TransitionReason::kGoal);
  // The planner stops producing valid trajectories: hold after planner_timeout (1 s).
  const std::uint64_t last = s.in.last_valid_trajectory_ns;
  for (int i = 0; i < 90; ++i) {
    s.healthy();
    ASSERT_FALSE(s.step().changed()) << i;
  }
  s.now = last + 1000 * kMs;
  s.healthy();
  const Transition t = s.step(20);
  EXPECT_EQ(t.reason, TransitionReason::kPlannerFailure);
  EXPECT_EQ(t.to, FlightState::kHold);
}

TEST(FlightState, EstimatorLostHoldsThenLands) {
  Sim s;
  s.to_tracking();
  s.in.estimator_tracking = false;  // VO lost tracking
  s.in.autopilot_heartbeat_ns = s.now;
  Transition t = s.step();
  EXPECT_EQ(t.reason, TransitionReason::kEstimatorLost);
  EXPECT_EQ(t.to, FlightState::kHold);
  // A goal while lost waits; lost for estimator_land_timeout_ns (2 s): land.
  s.in.command = GoalCommandInput::kFlyTo;
  for (int i = 0; i < 190; ++i) {
    s.in.autopilot_heartbeat_ns = s.now;
    ASSERT_FALSE(s.step().changed()) << i;
  }
  s.in.autopilot_heartbeat_ns = s.now;
  t = s.step(200);
  EXPECT_EQ(t.reason, TransitionReason::kEstimatorLost);
  EXPECT_EQ(t.from, FlightState::kHold);
  EXPECT_EQ(t.to, FlightState::kLand);

  // Recovered within the timeout: stays in hold, and a new goal resumes tracking.
  Sim r;
  r.to_tracking();
  r.in.estimator_tracking = false;
  r.in.autopilot_heartbeat_ns = r.now;
  ASSERT_EQ(r.step().to, FlightState::kHold);
  r.in.autopilot_heartbeat_ns = r.now + 1000 * kMs;  // the link stays fine
  EXPECT_FALSE(r.step(1000).changed());
  r.healthy();
  EXPECT_FALSE(r.step().changed());
  r.now += 3000 * kMs;  // long after: the earlier loss does not count any more
  r.healthy();
  r.in.last_valid_trajectory_ns = r.now;
  r.in.command = GoalCommandInput::kFlyTo;
  EXPECT_EQ(r.step().reason, TransitionReason::kGoal);
}

TEST(FlightState, LinkLossLands) {
  Transition t;

  Sim l;
  l.to_tracking();
  l.in.odometry_stamp_ns = l.now + 600 * kMs;  // odometry fine, autopilot silent 600 ms
  t = l.step(600);
  EXPECT_EQ(t.reason, TransitionReason::kLinkLost);
  EXPECT_EQ(t.to, FlightState::kLand);

  Sim o;
  o.to_tracking();
  o.in.offboard = false;  // pilot switched mode
  o.healthy();
  EXPECT_EQ(o.step().reason, TransitionReason::kOffboardLost);
  EXPECT_EQ(o.fsm.state(), FlightState::kIdle);
}

TEST(FlightState, ReadyFallsBackToIdle) {
  Sim s;
  s.healthy();
  s.in.armed = true;
  ASSERT_EQ(s.step().reason, TransitionReason::kPreflightOk);
  s.in.odometry_stamp_ns = s.now - 500 * kMs;  // stale odometry
  s.in.autopilot_heartbeat_ns = s.now;
  EXPECT_EQ(s.step().reason, TransitionReason::kEstimatorLost);
  EXPECT_EQ(s.fsm.state(), FlightState::kIdle);
  // A goal before offboard does nothing.
  s.healthy();
  s.in.command = GoalCommandInput::kFlyTo;
  EXPECT_EQ(s.step().reason, TransitionReason::kPreflightOk);
  s.healthy();
  s.in.armed = false;
  EXPECT_EQ(s.step().reason, TransitionReason::kDisarmed);
}

}  // namespace
}  // namespace apace::guidance

// rt/ between messages and modules/guidance: a trajectory message is viewed without a copy and
// samples as the planner's spline; odometry becomes the vehicle state (heading from the
// quaternion); a setpoint goes out stamped and passes the receiver's check; the message
// conversions to_message / hold_trajectory; the autopilot status into the state machine.
#include <gtest/gtest.h>

#include <cmath>

#include "apace/guidance/setpoint_generator.hpp"
#include "apace/guidance/trajectory_sampler.hpp"
#include "apace/planner/trajectory.hpp"
#include "apace/rt/autopilot_inputs.hpp"
#include "apace/rt/guidance_messages.hpp"
#include "apace/rt/trajectory_message.hpp"

namespace apace::rt {
namespace {

using guidance::FlightInputs;
using guidance::FlightState;
using guidance::Transition;
using guidance::TransitionReason;

constexpr std::uint64_t kSec = 1'000'000'000ull;
constexpr std::uint64_t kMs = 1'000'000ull;

Trajectory curve() {
  Trajectory tr;
  PositionSpline::ControlPoints q(3, 9);
  YawSpline::ControlPoints y(1, 9);
  for (int i = 0; i < 9; ++i) {
    q.col(i) = Eigen::Vector3d(0.3 * i, 0.02 * i * i, 1.0 + 0.01 * i);
    y(0, i) = -0.1 * i;
  }
  tr.position = PositionSpline(q, 0.2);
  tr.yaw = YawSpline(y, 0.2);
  return tr;
}

TEST(RtGuidanceMessages, TrajectoryViewAliasesTheMessageAndSamplesTheSpline) {
  const Trajectory tr = curve();
  msg::Trajectory m{};
  ASSERT_TRUE(to_message(tr, 3 * kSec, 7, 8, m));
  stamp(m.header, msg::kFrameMapEnu, 1, 4 * kSec);
  ASSERT_EQ(check(m), Rejection::kNone);
  const guidance::TrajectoryView v = view_of(m);
  EXPECT_EQ(v.position_m, m.position_m);
  EXPECT_EQ(v.yaw_rad, m.yaw_rad);
  EXPECT_EQ(v.plan_id, 7u);
  EXPECT_EQ(v.goal_id, 8u);
  EXPECT_EQ(v.stamp_ns, 4 * kSec);
  EXPECT_TRUE(guidance::well_formed(v));
  EXPECT_DOUBLE_EQ(guidance::trajectory_duration_s(v), tr.duration_s());
  for (double t = 0.0; t <= tr.duration_s(); t += 0.05) {
    const guidance::TrajectorySample s = guidance::sample_trajectory(v, 3 * kSec + static_cast<std::uint64_t>(t * 1e9));
    for (int d = 0; d < 3; ++d) EXPECT_NEAR(s.position_m[d], tr.position.position(s.t_s)[d], 1e-12);
    EXPECT_NEAR(s.yaw_rad, tr.yaw.position(s.t_s)[0], 1e-12);
  }
}

TEST(RtGuidanceMessages, OdometryBecomesTheVehicleState) {
  msg::Odometry o{};
  stamp(o.header, msg::kFrameMapEnu, 1, 5 * kSec);
  o.position_m[0] = 1.0, o.position_m[1] = -2.0, o.position_m[2] = 1.5;
  o.velocity_mps[0] = 0.5, o.velocity_mps[2] = -0.25;
  const double yaw = 0.7;  // about ENU z
  o.orientation_xyzw[2] = std::sin(yaw / 2), o.orientation_xyzw[3] = std::cos(yaw / 2);
  const guidance::VehicleState s = vehicle_state_of(o);
  EXPECT_EQ(s.stamp_ns, 5 * kSec);
  for (int d = 0; d < 3; ++d) {
    EXPECT_EQ(s.position_m[d], o.position_m[d]);
    EXPECT_EQ(s.velocity_mps[d], o.velocity_mps[d]);
  }
  EXPECT_NEAR(s.yaw_rad, yaw, 1e-12);
}

TEST(RtGuidanceMessages, SetpointGoesOutStampedAndChecked) {
  guidance::Setpoint g;
  g.plan_id = 4;
  g.mode = guidance::SetpointMode::kRejoining;
  for (int d = 0; d < 3; ++d) g.position_m[d] = d, g.velocity_mps[d] = 0.1 * d, g.acceleration_mps2[d] = -0.2 * d;
  g.yaw_rad = 0.3, g.yaw_rate_radps = -0.1;
  msg::Setpoint m{};
  to_message(g, 11, 6 * kSec, m);
  EXPECT_EQ(check(m), Rejection::kNone);
  EXPECT_EQ(m.header.seq, 11u);
  EXPECT_EQ(m.header.stamp_ns, 6 * kSec);
  EXPECT_EQ(m.header.frame, msg::kFrameMapEnu);
  EXPECT_EQ(m.mode, static_cast<std::uint8_t>(msg::SetpointMode::kRejoining));
  EXPECT_EQ(m.plan_id, 4u);
  for (int d = 0; d < 3; ++d) {
    EXPECT_EQ(m.position_m[d], g.position_m[d]);
    EXPECT_EQ(m.velocity_mps[d], g.velocity_mps[d]);
    EXPECT_EQ(m.acceleration_mps2[d], g.acceleration_mps2[d]);
  }
  EXPECT_EQ(m.yaw_rad, 0.3);
  EXPECT_EQ(m.yaw_rate_radps, -0.1);
}

TEST(RtGuidanceMessages, GoalCommands) {
  EXPECT_EQ(command_input(static_cast<std::uint8_t>(msg::GoalCommand::kFlyTo)), guidance::GoalCommandInput::kFlyTo);
  EXPECT_EQ(command_input(static_cast<std::uint8_t>(msg::GoalCommand::kHold)), guidance::GoalCommandInput::kHold);
  EXPECT_EQ(command_input(static_cast<std::uint8_t>(msg::GoalCommand::kLand)), guidance::GoalCommandInput::kLand);
  EXPECT_EQ(command_input(200), guidance::GoalCommandInput::kNone);
}

TEST(RtTrajectoryMessage, CapacityAndHold) {
  Trajectory big;
  big.position = PositionSpline(PositionSpline::ControlPoints::Zero(3, msg::kMaxControlPoints + 1), 0.1);
  msg::Trajectory m{};
  const Status s = to_message(big, 0, 1, 1, m);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kCapacityExceeded);
  const double p[3] = {1, 2, 3};
  hold_trajectory(p, 0.5, 5 * kSec, 2, 3, m);
  stamp(m.header, msg::kFrameMapEnu, 1, 5 * kSec);
  ASSERT_EQ(check(m), Rejection::kNone);
  const guidance::TrajectorySample h = guidance::sample_trajectory(view_of(m), 6 * kSec);
  EXPECT_DOUBLE_EQ(h.position_m[1], 2.0);
  EXPECT_DOUBLE_EQ(h.velocity_mps[1], 0.0);
  EXPECT_DOUBLE_EQ(h.yaw_rad, 0.5);
}

struct Sim {
  guidance::FlightStateMachine fsm;
  FlightInputs in;
  std::uint64_t now = 1000 * kMs;
};

// rt/apace/autopilot/status drives the autopilot inputs: PX4's reported arming and offboard
// state pass through; a heartbeat-only (Cyphal) status never reports armed; a lost link's
// last_heard_ns stops, and the machine lands on the link timeout.
TEST(RtFlightState, AutopilotStatusFeedsTheInputs) {
  msg::AutopilotStatus px4{};
  px4.link = static_cast<std::uint8_t>(msg::AutopilotLinkKind::kPx4);
  px4.last_heard_ns = 1234;
  px4.state_known = true;
  px4.armed = true;
  px4.offboard = true;
  FlightInputs in;
  apply_autopilot_status(px4, in);
  EXPECT_EQ(in.autopilot_heartbeat_ns, 1234u);
  EXPECT_TRUE(in.armed);
  EXPECT_TRUE(in.offboard);
  msg::AutopilotStatus cyphal = px4;
  cyphal.state_known = false;  // heartbeats carry no arming state
  apply_autopilot_status(cyphal, in);
  EXPECT_FALSE(in.armed);
  EXPECT_FALSE(in.offboard);

  Sim sim;
  px4.last_heard_ns = sim.now;
  apply_autopilot_status(px4, sim.in);
  sim.in.odometry_stamp_ns = sim.now;
  sim.in.estimator_tracking = true;
  sim.in.landed = false;
  Transition t = sim.fsm.update(sim.in, sim.now);
  EXPECT_EQ(t.to, FlightState::kReady);
  t = sim.fsm.update(sim.in, sim.now);
  EXPECT_EQ(t.to, FlightState::kOffboard) << reason_name(t.reason);
  // The link goes quiet: last_heard_ns stays, time moves past the link timeout.
  sim.now += 600 * kMs;
  sim.in.odometry_stamp_ns = sim.now;
  apply_autopilot_status(px4, sim.in);
  t = sim.fsm.update(sim.in, sim.now);
  EXPECT_EQ(t.reason, TransitionReason::kLinkLost);
  EXPECT_EQ(t.to, FlightState::kLand);
}

}  // namespace
}  // namespace apace::rt

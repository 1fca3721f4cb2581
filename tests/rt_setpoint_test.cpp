// rt/ trajectory sampling and the setpoint generator: sampling matches modules/bspline;
// stale trajectory or odometry, non-finite samples and jumps hold the last position with
// zero velocity; tracking resumes with a fresh trajectory; no NaN ever leaves.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "apace/bspline/uniform_bspline.hpp"
#include "apace/planner/trajectory.hpp"
#include "apace/rt/setpoint_generator.hpp"
#include "apace/rt/trajectory_message.hpp"
#include "apace/rt/trajectory_sampler.hpp"

namespace apace::rt {
namespace {

constexpr std::uint64_t kSec = 1'000'000'000ull;

// A straight 8-point spline along x with a yaw ramp.
Trajectory line_trajectory(double x0 = 0.0) {
  Trajectory tr;
  PositionSpline::ControlPoints q(3, 8);
  YawSpline::ControlPoints y(1, 8);
  for (int i = 0; i < 8; ++i) {
    q.col(i) = Eigen::Vector3d(x0 + 0.2 * i, 0.1 * i * i * 0.05, 1.0);
    y(0, i) = 0.05 * i;
  }
  tr.position = PositionSpline(q, 0.25);
  tr.yaw = YawSpline(y, 0.25);
  return tr;
}

msg::Trajectory message_of(const Trajectory& tr, std::uint64_t start_ns, std::uint64_t stamp_ns, std::uint32_t id = 1) {
  msg::Trajectory m{};
  EXPECT_TRUE(to_message(tr, start_ns, id, 1, m));
  stamp(m.header, msg::kFrameMapEnu, id, stamp_ns);
  EXPECT_EQ(check(m), Rejection::kNone);
  return m;
}

msg::Odometry odometry_at(double x, std::uint64_t stamp_ns) {
  msg::Odometry o{};
  stamp(o.header, msg::kFrameMapEnu, 1, stamp_ns);
  o.position_m[0] = x;
  o.position_m[2] = 1.0;
  o.orientation_xyzw[3] = 1.0;
  return o;
}

TEST(RtTrajectorySampler, MatchesUniformBSpline) {
  const Trajectory tr = line_trajectory();
  const msg::Trajectory m = message_of(tr, 10 * kSec, 10 * kSec);
  EXPECT_DOUBLE_EQ(trajectory_duration_s(m), tr.duration_s());
  for (double t = 0.0; t <= tr.duration_s(); t += 0.037) {
    const TrajectorySample s = sample_trajectory(m, 10 * kSec + static_cast<std::uint64_t>(t * 1e9));
    for (int d = 0; d < 3; ++d) {
      EXPECT_NEAR(s.position_m[d], tr.position.position(s.t_s)[d], 1e-12);
      EXPECT_NEAR(s.velocity_mps[d], tr.position.velocity(s.t_s)[d], 1e-9);
      EXPECT_NEAR(s.acceleration_mps2[d], tr.position.acceleration(s.t_s)[d], 1e-8);
    }
    EXPECT_NEAR(s.yaw_rad, tr.yaw.position(s.t_s)[0], 1e-12);
    EXPECT_NEAR(s.yaw_rate_radps, tr.yaw.velocity(s.t_s)[0], 1e-9);
  }
  // Before the start: the start state; after the end: the end at rest.
  const TrajectorySample before = sample_trajectory(m, 9 * kSec);
  EXPECT_NEAR(before.position_m[0], tr.position.position(0.0)[0], 1e-12);
  const TrajectorySample after = sample_trajectory(m, 30 * kSec);
  EXPECT_TRUE(after.finished);
  EXPECT_NEAR(after.position_m[0], tr.position.position(tr.duration_s())[0], 1e-12);
  EXPECT_EQ(after.velocity_mps[0], 0.0);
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
  const TrajectorySample h = sample_trajectory(m, 6 * kSec);
  EXPECT_DOUBLE_EQ(h.position_m[1], 2.0);
  EXPECT_DOUBLE_EQ(h.velocity_mps[1], 0.0);
  EXPECT_DOUBLE_EQ(h.yaw_rad, 0.5);
}

SetpointLimits limits() {
  SetpointLimits l;
  l.max_trajectory_age_ns = static_cast<std::int64_t>(kSec);
  l.max_odometry_age_ns = static_cast<std::int64_t>(kSec / 5);
  l.max_jump_m = 0.3;
  return l;
}

void expect_finite(const msg::Setpoint& s) {
  for (int d = 0; d < 3; ++d) {
    EXPECT_TRUE(std::isfinite(s.position_m[d]));
    EXPECT_TRUE(std::isfinite(s.velocity_mps[d]));
    EXPECT_TRUE(std::isfinite(s.acceleration_mps2[d]));
  }
  EXPECT_TRUE(std::isfinite(s.yaw_rad));
  EXPECT_TRUE(std::isfinite(s.yaw_rate_radps));
  EXPECT_EQ(check(s), Rejection::kNone);
}

TEST(RtSetpointGenerator, NothingBeforeOdometryThenIdleAtOdometry) {
  SetpointGenerator g(limits());
  msg::Setpoint s{};
  EXPECT_FALSE(g.step(kSec, s));
  g.set_odometry(odometry_at(0.4, kSec));
  ASSERT_TRUE(g.step(kSec, s));
  EXPECT_EQ(s.mode, static_cast<std::uint8_t>(msg::SetpointMode::kIdle));
  EXPECT_DOUBLE_EQ(s.position_m[0], 0.4);
  EXPECT_EQ(s.velocity_mps[0], 0.0);
  EXPECT_EQ(g.last_reason(), HoldReason::kNoTrajectory);
  expect_finite(s);
}

TEST(RtSetpointGenerator, TracksThenHoldsWhenTrajectoryIsStale) {
  SetpointGenerator g(limits());
  const Trajectory tr = line_trajectory();
  const std::uint64_t t0 = 10 * kSec;
  g.set_odometry(odometry_at(tr.position.position(0)[0], t0));
  g.set_trajectory(message_of(tr, t0, t0));
  msg::Setpoint s{};
  std::uint64_t now = t0;
  double last_x = -1;
  for (; now <= t0 + kSec; now += kSec / 100) {  // 100 Hz for 1 s: fresh (age <= 1 s)
    g.set_odometry(odometry_at(0.0, now));
    ASSERT_TRUE(g.step(now, s));
    expect_finite(s);
    ASSERT_EQ(s.mode, static_cast<std::uint8_t>(msg::SetpointMode::kTracking)) << (now - t0);
    EXPECT_GE(s.position_m[0], last_x);
    last_x = s.position_m[0];
  }
  EXPECT_GT(s.velocity_mps[0], 0.1);
  // One period after the age limit: holding where it was, zero velocity.
  now = t0 + kSec + kSec / 100;
  g.set_odometry(odometry_at(0.0, now));
  ASSERT_TRUE(g.step(now, s));
  EXPECT_EQ(s.mode, static_cast<std::uint8_t>(msg::SetpointMode::kHolding));
  EXPECT_EQ(g.last_reason(), HoldReason::kStaleTrajectory);
  EXPECT_DOUBLE_EQ(s.position_m[0], last_x);
  EXPECT_EQ(s.velocity_mps[0], 0.0);
  EXPECT_EQ(s.acceleration_mps2[0], 0.0);
  EXPECT_EQ(s.yaw_rate_radps, 0.0);
  // Still holding the same point later.
  ASSERT_TRUE(g.step(now + kSec, s));
  EXPECT_DOUBLE_EQ(s.position_m[0], last_x);
  EXPECT_GT(g.counters().held_stale, 0u);
}

TEST(RtSetpointGenerator, HoldsOnStaleOdometryAndResumes) {
  SetpointGenerator g(limits());
  const Trajectory tr = line_trajectory();
  const std::uint64_t t0 = 10 * kSec;
  g.set_odometry(odometry_at(0.0, t0));
  g.set_trajectory(message_of(tr, t0, t0));
  msg::Setpoint s{};
  ASSERT_TRUE(g.step(t0 + kSec / 10, s));
  EXPECT_EQ(s.mode, static_cast<std::uint8_t>(msg::SetpointMode::kTracking));
  ASSERT_TRUE(g.step(t0 + kSec / 2, s));  // odometry 0.5 s old > 0.2 s
  EXPECT_EQ(s.mode, static_cast<std::uint8_t>(msg::SetpointMode::kHolding));
  EXPECT_EQ(g.last_reason(), HoldReason::kStaleOdometry);
  const double held = s.position_m[0];
  // Fresh odometry and a fresh trajectory starting at the held point: tracking again.
  const std::uint64_t t1 = t0 + kSec / 2 + kSec / 100;
  g.set_odometry(odometry_at(held, t1));
  g.set_trajectory(message_of(line_trajectory(held - tr.position.position(0)[0]), t1, t1, 2));
  ASSERT_TRUE(g.step(t1, s));
  EXPECT_EQ(s.mode, static_cast<std::uint8_t>(msg::SetpointMode::kTracking));
  EXPECT_EQ(s.plan_id, 2u);
  EXPECT_NEAR(s.position_m[0], held, 1e-9);
}

TEST(RtSetpointGenerator, RefusesJumpsAndNonFiniteSamples) {
  SetpointGenerator g(limits());
  const std::uint64_t t0 = 10 * kSec;
  g.set_odometry(odometry_at(0.0, t0));
  g.set_trajectory(message_of(line_trajectory(), t0, t0));
  msg::Setpoint s{};
  ASSERT_TRUE(g.step(t0, s));
  const double x = s.position_m[0];
  // A trajectory 2 m away (> max_jump_m 0.3): hold instead of jumping.
  g.set_trajectory(message_of(line_trajectory(2.0), t0, t0, 2));
  ASSERT_TRUE(g.step(t0 + kSec / 100, s));
  EXPECT_EQ(s.mode, static_cast<std::uint8_t>(msg::SetpointMode::kHolding));
  EXPECT_EQ(g.last_reason(), HoldReason::kJump);
  EXPECT_DOUBLE_EQ(s.position_m[0], x);
  // A trajectory that slipped past the checks with a NaN: held, and no NaN emitted.
  msg::Trajectory bad = message_of(line_trajectory(), t0, t0, 3);
  bad.position_m[0] = std::numeric_limits<double>::quiet_NaN();
  g.set_trajectory(bad);
  ASSERT_TRUE(g.step(t0 + kSec / 50, s));
  EXPECT_EQ(g.last_reason(), HoldReason::kNonFinite);
  expect_finite(s);
  EXPECT_DOUBLE_EQ(s.position_m[0], x);
  EXPECT_EQ(g.counters().held_jump, 1u);
  EXPECT_EQ(g.counters().held_nonfinite, 1u);
}

}  // namespace
}  // namespace apace::rt

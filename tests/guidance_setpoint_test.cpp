// modules/guidance: trajectory sampling and the setpoint generator: sampling matches modules/bspline;
// stale trajectory or odometry, non-finite samples and trajectories beyond
// max_rejoin_distance_m hold the last position with zero velocity; a trajectory further than
// max_jump_m is rejoined at rejoin_speed_mps with bounded steps, then tracked exactly;
// tracking resumes with a fresh trajectory; no NaN ever leaves. The planner's start state
// (plan_start): latency is no deviation; a restart is the trajectory state shifted.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "apace/bspline/uniform_bspline.hpp"
#include "apace/guidance/plan_start.hpp"
#include "apace/guidance/setpoint_generator.hpp"
#include "apace/guidance/trajectory_sampler.hpp"
#include "apace/planner/trajectory.hpp"
#include "support/alloc_guard.hpp"
#include "support/guidance_trajectory.hpp"

namespace apace::guidance {
namespace {

using test::TestTrajectory;

constexpr std::uint64_t kSec = 1'000'000'000ull;

// A straight 8-point spline along x with a yaw ramp.
Trajectory line_trajectory(double x0 = 0.0, double y0 = 0.0) {
  Trajectory tr;
  PositionSpline::ControlPoints q(3, 8);
  YawSpline::ControlPoints y(1, 8);
  for (int i = 0; i < 8; ++i) {
    q.col(i) = Eigen::Vector3d(x0 + 0.2 * i, y0 + 0.1 * i * i * 0.05, 1.0);
    y(0, i) = 0.05 * i;
  }
  tr.position = PositionSpline(q, 0.25);
  tr.yaw = YawSpline(y, 0.25);
  return tr;
}

TestTrajectory message_of(const Trajectory& tr, std::uint64_t start_ns, std::uint64_t stamp_ns, std::uint32_t id = 1) {
  TestTrajectory m = test::trajectory_of(tr, start_ns, stamp_ns, id);
  EXPECT_TRUE(well_formed(m));
  return m;
}

VehicleState odometry_at(double x, std::uint64_t stamp_ns) {
  VehicleState o;
  o.stamp_ns = stamp_ns;
  o.position_m[0] = x;
  o.position_m[2] = 1.0;
  return o;
}

TEST(TrajectorySampler, MatchesUniformBSpline) {
  const Trajectory tr = line_trajectory();
  const TestTrajectory m = message_of(tr, 10 * kSec, 10 * kSec);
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

SetpointLimits limits() {
  SetpointLimits l;
  l.max_trajectory_age_ns = static_cast<std::int64_t>(kSec);
  l.max_odometry_age_ns = static_cast<std::int64_t>(kSec / 5);
  l.max_jump_m = 0.3;
  return l;
}

void expect_finite(const Setpoint& s) {
  for (int d = 0; d < 3; ++d) {
    EXPECT_TRUE(std::isfinite(s.position_m[d]));
    EXPECT_TRUE(std::isfinite(s.velocity_mps[d]));
    EXPECT_TRUE(std::isfinite(s.acceleration_mps2[d]));
  }
  EXPECT_TRUE(std::isfinite(s.yaw_rad));
  EXPECT_TRUE(std::isfinite(s.yaw_rate_radps));
}

TEST(SetpointGenerator, NothingBeforeOdometryThenIdleAtOdometry) {
  SetpointGenerator g(limits());
  Setpoint s{};
  EXPECT_FALSE(g.step(kSec, s));
  g.set_vehicle_state(odometry_at(0.4, kSec));
  ASSERT_TRUE(g.step(kSec, s));
  EXPECT_EQ(s.mode, SetpointMode::kIdle);
  EXPECT_DOUBLE_EQ(s.position_m[0], 0.4);
  EXPECT_EQ(s.velocity_mps[0], 0.0);
  EXPECT_EQ(g.last_reason(), HoldReason::kNoTrajectory);
  expect_finite(s);
}

TEST(SetpointGenerator, TracksThenHoldsWhenTrajectoryIsStale) {
  SetpointGenerator g(limits());
  const Trajectory tr = line_trajectory();
  const std::uint64_t t0 = 10 * kSec;
  g.set_vehicle_state(odometry_at(tr.position.position(0)[0], t0));
  g.set_trajectory(message_of(tr, t0, t0));
  Setpoint s{};
  std::uint64_t now = t0;
  double last_x = -1;
  for (; now <= t0 + kSec; now += kSec / 100) {  // 100 Hz for 1 s: fresh (age <= 1 s)
    g.set_vehicle_state(odometry_at(0.0, now));
    ASSERT_TRUE(g.step(now, s));
    expect_finite(s);
    ASSERT_EQ(s.mode, SetpointMode::kTracking) << (now - t0);
    EXPECT_GE(s.position_m[0], last_x);
    last_x = s.position_m[0];
  }
  const double v_last = s.velocity_mps[0];
  const double speed = std::hypot(s.velocity_mps[0], s.velocity_mps[1], s.velocity_mps[2]);
  EXPECT_GT(v_last, 0.1);
  // One period after the age limit: holding, braking at hold_deceleration_mps2 on.
  now = t0 + kSec + kSec / 100;
  g.set_vehicle_state(odometry_at(0.0, now));
  ASSERT_TRUE(g.step(now, s));
  EXPECT_EQ(s.mode, SetpointMode::kHolding);
  EXPECT_EQ(g.last_reason(), HoldReason::kStaleTrajectory);
  EXPECT_GT(s.position_m[0], last_x);
  EXPECT_LT(s.velocity_mps[0], v_last);
  EXPECT_GT(s.velocity_mps[0], v_last - 3.0 * 0.01 - 0.02);  // the trajectory itself also slows a little
  EXPECT_LT(s.acceleration_mps2[0], 0.0);
  // Standing a second later (100 Hz steps), within the braking distance, and there after that.
  for (int k = 1; k <= 100; ++k) ASSERT_TRUE(g.step(now + k * kSec / 100, s));
  const double stood = s.position_m[0];
  EXPECT_EQ(s.velocity_mps[0], 0.0);
  EXPECT_EQ(s.acceleration_mps2[0], 0.0);
  EXPECT_EQ(s.yaw_rate_radps, 0.0);
  EXPECT_LE(stood, last_x + speed * speed / (2 * 3.0) + 1e-3);
  ASSERT_TRUE(g.step(now + 2 * kSec, s));
  EXPECT_DOUBLE_EQ(s.position_m[0], stood);
  EXPECT_GT(g.counters().held_stale, 0u);
}

TEST(SetpointGenerator, HoldsOnStaleOdometryAndResumes) {
  SetpointGenerator g(limits());
  const Trajectory tr = line_trajectory();
  const std::uint64_t t0 = 10 * kSec;
  g.set_vehicle_state(odometry_at(0.0, t0));
  g.set_trajectory(message_of(tr, t0, t0));
  Setpoint s{};
  ASSERT_TRUE(g.step(t0 + kSec / 10, s));
  EXPECT_EQ(s.mode, SetpointMode::kTracking);
  ASSERT_TRUE(g.step(t0 + kSec / 2, s));  // odometry 0.5 s old > 0.2 s
  EXPECT_EQ(s.mode, SetpointMode::kHolding);
  EXPECT_EQ(g.last_reason(), HoldReason::kStaleOdometry);
  const double held = s.position_m[0];
  // Fresh odometry and a fresh trajectory starting at the held point: tracking again.
  const std::uint64_t t1 = t0 + kSec / 2 + kSec / 100;
  g.set_vehicle_state(odometry_at(held, t1));
  g.set_trajectory(message_of(line_trajectory(held - tr.position.position(0)[0]), t1, t1, 2));
  ASSERT_TRUE(g.step(t1, s));
  EXPECT_EQ(s.mode, SetpointMode::kTracking);
  EXPECT_EQ(s.plan_id, 2u);
  EXPECT_NEAR(s.position_m[0], held, 1e-9);
}

TEST(SetpointGenerator, RefusesJumpsAndNonFiniteSamples) {
  SetpointGenerator g(limits());
  const std::uint64_t t0 = 10 * kSec;
  g.set_vehicle_state(odometry_at(0.0, t0));
  g.set_trajectory(message_of(line_trajectory(), t0, t0));
  Setpoint s{};
  ASSERT_TRUE(g.step(t0, s));
  const double x = s.position_m[0], v = s.velocity_mps[0];
  const double speed = std::hypot(s.velocity_mps[0], s.velocity_mps[1], s.velocity_mps[2]);
  // A trajectory 2 m away (> max_jump_m 0.3): hold instead of jumping (braking straight on
  // from the sample's velocity: the new trajectory is not the path it was on).
  g.set_trajectory(message_of(line_trajectory(2.0), t0, t0, 2));
  ASSERT_TRUE(g.step(t0 + kSec / 100, s));
  EXPECT_EQ(s.mode, SetpointMode::kHolding);
  EXPECT_EQ(g.last_reason(), HoldReason::kJump);
  const double slowed = 1.0 - 3.0 * 0.01 / speed;  // one period at 3 m/s²
  EXPECT_NEAR(s.velocity_mps[0], v * slowed, 1e-9);
  EXPECT_NEAR(s.position_m[0], x + 0.01 * 0.5 * (v + v * slowed), 1e-9);
  // A trajectory that slipped past the checks with a NaN: held, and no NaN emitted.
  TestTrajectory bad = message_of(line_trajectory(), t0, t0, 3);
  bad.position_m[0] = std::numeric_limits<double>::quiet_NaN();
  g.set_trajectory(bad);
  ASSERT_TRUE(g.step(t0 + kSec / 50, s));
  EXPECT_EQ(g.last_reason(), HoldReason::kNonFinite);
  expect_finite(s);
  EXPECT_GT(s.position_m[0], x);
  EXPECT_LE(s.position_m[0], x + v * v / (2 * 3.0) + 1e-9);
  EXPECT_EQ(g.counters().held_jump, 1u);
  EXPECT_EQ(g.counters().held_nonfinite, 1u);
}

SetpointLimits rejoin_limits() {
  SetpointLimits l = limits();
  l.rejoin_speed_mps = 1.0;
  l.max_rejoin_distance_m = 1.5;
  return l;
}

TestTrajectory still_at(double x, std::uint64_t stamp_ns, std::uint32_t id) {
  const double p[3] = {x, 0.0, 1.0};
  TestTrajectory m = test::standing_trajectory(p, 0.0, stamp_ns, stamp_ns, id);
  EXPECT_TRUE(well_formed(m));
  return m;
}

double distance(const double a[3], const double b[3]) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

// A still trajectory 1.005 m away (> max_jump_m 0.3, < max_rejoin_distance_m 1.5): 100 Hz
// steps of 1 m/s close 10 mm each, so 100 rejoining setpoints, then exact tracking.
TEST(SetpointGenerator, RejoinsAFartherTrajectoryAtTheClosingSpeed) {
  SetpointGenerator g(rejoin_limits());
  const std::uint64_t t0 = 10 * kSec, dt = kSec / 100;
  g.set_vehicle_state(odometry_at(0.0, t0));
  g.set_trajectory(still_at(0.0, t0, 1));
  Setpoint s{};
  ASSERT_TRUE(g.step(t0, s));
  ASSERT_EQ(s.mode, SetpointMode::kTracking);
  g.set_trajectory(still_at(1.005, t0, 2));
  int rejoining = 0;
  double last[3] = {s.position_m[0], s.position_m[1], s.position_m[2]};
  std::uint64_t now = t0;
  for (int k = 1; k <= 150; ++k) {
    now += dt;
    g.set_vehicle_state(odometry_at(0.0, now));
    g.set_trajectory(still_at(1.005, now, 2));  // re-sent (the planner's heartbeat): same plan
    ASSERT_TRUE(g.step(now, s));
    expect_finite(s);
    EXPECT_LE(distance(s.position_m, last), 0.01 + 1e-9) << k;
    for (int d = 0; d < 3; ++d) last[d] = s.position_m[d];
    if (s.mode == SetpointMode::kRejoining) {
      ++rejoining;
      EXPECT_EQ(k, rejoining) << "rejoining is one stretch";
      EXPECT_NEAR(s.position_m[0], 0.01 * k, 1e-9);
      EXPECT_NEAR(s.velocity_mps[0], 1.0, 1e-12);  // the closing velocity: the position's rate
      EXPECT_EQ(g.last_reason(), HoldReason::kNone);
    } else {
      ASSERT_EQ(s.mode, SetpointMode::kTracking) << k;
      EXPECT_DOUBLE_EQ(s.position_m[0], 1.005);
      EXPECT_EQ(s.velocity_mps[0], 0.0);
    }
  }
  EXPECT_EQ(rejoining, 100);
  EXPECT_EQ(g.counters().rejoining, 100u);
  EXPECT_EQ(g.counters().rejoins, 1u);
  EXPECT_EQ(g.counters().held_jump, 0u);
  EXPECT_EQ(g.counters().tracking, 51u);
}

// A moving trajectory 0.8 m to the side: every step is at most (|v| + rejoin speed)·dt and
// below max_jump_m, the velocity feed-forward is the emitted positions' rate, and once it
// has closed the setpoint is the sample itself.
TEST(SetpointGenerator, RejoinsAMovingTrajectoryWithBoundedSteps) {
  const SetpointLimits l = rejoin_limits();
  SetpointGenerator g(l);
  const std::uint64_t t0 = 10 * kSec, dt = kSec / 100;
  const Trajectory side = line_trajectory(0.0, 0.8);
  g.set_vehicle_state(odometry_at(0.0, t0));
  g.set_trajectory(still_at(0.0, t0, 1));
  Setpoint s{};
  ASSERT_TRUE(g.step(t0, s));
  const TestTrajectory m = message_of(side, t0, t0, 2);
  g.set_trajectory(m);
  double last[3] = {s.position_m[0], s.position_m[1], s.position_m[2]};
  double last_v[3] = {0, 0, 0};
  int rejoining = 0, tracking_after = 0;
  for (std::uint64_t now = t0 + dt; now <= t0 + kSec; now += dt) {
    g.set_vehicle_state(odometry_at(0.0, now));
    ASSERT_TRUE(g.step(now, s));
    expect_finite(s);
    const TrajectorySample x = sample_trajectory(m, now);
    const double v = std::sqrt(x.velocity_mps[0] * x.velocity_mps[0] + x.velocity_mps[1] * x.velocity_mps[1]);
    const double step = distance(s.position_m, last);
    EXPECT_LE(step, (v + l.rejoin_speed_mps) * 0.01 + 1e-3);  // + the trajectory's curvature over dt
    EXPECT_LT(step, l.max_jump_m);
    if (s.mode == SetpointMode::kRejoining) {
      EXPECT_EQ(tracking_after, 0) << "no rejoin after tracking again";
      if (rejoining > 0) {  // the emitted positions move at the previous feed-forward velocity
        for (int d = 0; d < 3; ++d) EXPECT_NEAR((s.position_m[d] - last[d]) / 0.01, last_v[d], 0.05) << d;
      }
      ++rejoining;
    } else {
      ASSERT_EQ(s.mode, SetpointMode::kTracking);
      ++tracking_after;
      for (int d = 0; d < 3; ++d) {
        EXPECT_DOUBLE_EQ(s.position_m[d], x.position_m[d]);
        EXPECT_DOUBLE_EQ(s.velocity_mps[d], x.velocity_mps[d]);
      }
    }
    for (int d = 0; d < 3; ++d) last[d] = s.position_m[d], last_v[d] = s.velocity_mps[d];
  }
  // 0.83 m from (0, 0) to the trajectory's start at 10 mm per step.
  EXPECT_GE(rejoining, 80);
  EXPECT_LE(rejoining, 86);
  EXPECT_GT(tracking_after, 10);
}

// A rejoin in progress goes on through a new trajectory, even one within max_jump_m: no step.
TEST(SetpointGenerator, NewTrajectoryDuringARejoinKeepsClosing) {
  SetpointGenerator g(rejoin_limits());
  const std::uint64_t t0 = 10 * kSec, dt = kSec / 100;
  g.set_vehicle_state(odometry_at(0.0, t0));
  g.set_trajectory(still_at(0.0, t0, 1));
  Setpoint s{};
  ASSERT_TRUE(g.step(t0, s));
  g.set_trajectory(still_at(1.0, t0, 2));
  std::uint64_t now = t0;
  for (int k = 0; k < 80; ++k) {
    now += dt;
    g.set_vehicle_state(odometry_at(0.0, now));
    ASSERT_TRUE(g.step(now, s));
  }
  ASSERT_EQ(s.mode, SetpointMode::kRejoining);
  const double x = s.position_m[0];
  EXPECT_NEAR(x, 0.8, 1e-9);
  // The next plan (joined to the trajectory: the same still point) 0.2 m ahead.
  g.set_trajectory(still_at(1.0, now, 3));
  now += dt;
  g.set_vehicle_state(odometry_at(0.0, now));
  ASSERT_TRUE(g.step(now, s));
  EXPECT_EQ(s.mode, SetpointMode::kRejoining);
  EXPECT_EQ(s.plan_id, 3u);
  EXPECT_NEAR(s.position_m[0], x + 0.01, 1e-9);
  EXPECT_EQ(g.counters().rejoins, 1u);
}

// The absolute bound: a trajectory beyond max_rejoin_distance_m holds (held_jump), one within
// it is rejoined; held on stale odometry while the trajectory moved on, it rejoins too.
TEST(SetpointGenerator, HoldsBeyondTheRejoinDistanceAndRejoinsAfterAStaleHold) {
  SetpointGenerator g(rejoin_limits());
  const std::uint64_t t0 = 10 * kSec, dt = kSec / 100;
  g.set_vehicle_state(odometry_at(0.0, t0));
  g.set_trajectory(still_at(0.0, t0, 1));
  Setpoint s{};
  ASSERT_TRUE(g.step(t0, s));
  g.set_trajectory(still_at(1.6, t0, 2));
  for (int k = 1; k <= 3; ++k) {
    g.set_vehicle_state(odometry_at(0.0, t0 + k * dt));
    ASSERT_TRUE(g.step(t0 + k * dt, s));
    EXPECT_EQ(s.mode, SetpointMode::kHolding);
    EXPECT_EQ(g.last_reason(), HoldReason::kJump);
    EXPECT_DOUBLE_EQ(s.position_m[0], 0.0);
    EXPECT_EQ(s.velocity_mps[0], 0.0);
  }
  EXPECT_EQ(g.counters().held_jump, 3u);
  g.set_trajectory(still_at(1.4, t0, 3));
  std::uint64_t now = t0 + 4 * dt;
  g.set_vehicle_state(odometry_at(0.0, now));
  ASSERT_TRUE(g.step(now, s));
  EXPECT_EQ(s.mode, SetpointMode::kRejoining);
  EXPECT_NEAR(s.position_m[0], 0.01, 1e-9);

  // A moving trajectory; the odometry stops (0.5 s: stale) while the trajectory moves on by
  // more than max_jump_m; fresh odometry again: rejoined, not held.
  SetpointGenerator h(rejoin_limits());
  const Trajectory tr = line_trajectory();
  h.set_vehicle_state(odometry_at(0.0, t0));
  h.set_trajectory(message_of(tr, t0, t0, 1));
  ASSERT_TRUE(h.step(t0, s));
  ASSERT_TRUE(h.step(t0 + kSec / 2, s));
  EXPECT_EQ(h.last_reason(), HoldReason::kStaleOdometry);
  const double held = s.position_m[0];
  now = t0 + kSec / 2 + dt;
  h.set_vehicle_state(odometry_at(held, now));
  ASSERT_TRUE(h.step(now, s));
  EXPECT_GT(sample_trajectory(message_of(tr, t0, t0, 1), now).position_m[0] - held, 0.3);
  EXPECT_EQ(s.mode, SetpointMode::kRejoining);
  EXPECT_LT(std::fabs(s.position_m[0] - held), 0.02);
  expect_finite(s);
}

// The setpoint period allocates nothing (the guard sees malloc outside sanitizer builds, and
// Eigen's heap check where asserts are on): taking a
// trajectory and a vehicle state, tracking, rejoining a trajectory 1 m to the side, braking to
// a hold on stale odometry and standing.
TEST(SetpointGenerator, AllocatesNothingPerPeriod) {
  SetpointGenerator g(rejoin_limits());
  const std::uint64_t t0 = 10 * kSec, dt = kSec / 100;
  const TestTrajectory line = message_of(line_trajectory(), t0, t0, 1);
  const TestTrajectory side = message_of(line_trajectory(0.0, 1.0), t0, t0, 2);
  const TrajectoryView line_view = line, side_view = side;
  Setpoint s{};
  std::uint64_t now = t0;
  g.set_vehicle_state(odometry_at(0.0, now));
  ASSERT_TRUE(g.set_trajectory(line_view));
  ASSERT_TRUE(g.step(now, s));
  {
    // Aborts at an allocating call with its stack (tests/support/alloc_guard.hpp).
    apace::testing::AllocationGuard guard({.eigen = true});
    for (int k = 1; k <= 300; ++k) {
      now += dt;
      const TrajectoryView& v = k < 100 ? line_view : side_view;
      TrajectoryView fresh = v;
      fresh.stamp_ns = now;
      (void)g.set_trajectory(fresh);
      if (k < 200) g.set_vehicle_state(odometry_at(0.0, now));  // then stale: a hold
      (void)g.step(now, s);
    }
  }
  EXPECT_GT(g.counters().tracking, 0u);
  EXPECT_EQ(g.counters().rejoins, 1u);
  EXPECT_GT(g.counters().held_stale, 50u);
  expect_finite(s);
}


// The planner's start state: without a trajectory the odometry; odometry that is only late
// (on the trajectory at its own stamp) is no deviation; 1 m off it is a restart at the
// trajectory's state shifted by that 1 m.
TEST(GuidancePlanStart, LatencyIsNoDeviationAndARestartIsTheShiftedTrajectoryState) {
  const Trajectory tr = line_trajectory();
  const std::uint64_t t0 = 10 * kSec;
  const TestTrajectory m = message_of(tr, t0, t0);
  const TrajectoryView mv = m;
  PlanRequest req;
  VehicleState o = odometry_at(0.3, t0);
  o.velocity_mps[0] = 0.5;
  PlanStart ps = plan_start(nullptr, o, t0, 0.3, req);
  EXPECT_FALSE(ps.restart);
  EXPECT_DOUBLE_EQ(req.start.position_m.x(), 0.3);
  EXPECT_DOUBLE_EQ(req.start.velocity_mps.x(), 0.5);
  EXPECT_EQ(req.start.acceleration_mps2.norm(), 0.0);

  // The odometry (stamp t0 + 0.3 s) is where the trajectory was then; the plan starts at
  // t0 + 0.7 s, about 0.3 m further on (a comparison at t0 + 0.7 s would exceed 0.3 m).
  const std::uint64_t odom_ns = t0 + 3 * kSec / 10, start_ns = t0 + 7 * kSec / 10;
  const TrajectorySample then = sample_trajectory(m, odom_ns), at = sample_trajectory(m, start_ns);
  ASSERT_GT(std::hypot(at.position_m[0] - then.position_m[0], at.position_m[1] - then.position_m[1]), 0.3);
  VehicleState late = odometry_at(then.position_m[0], odom_ns);
  late.position_m[1] = then.position_m[1];
  late.position_m[2] = then.position_m[2];
  ps = plan_start(&mv, late, start_ns, 0.3, req);
  EXPECT_FALSE(ps.restart);
  EXPECT_NEAR(ps.deviation_m, 0.0, 1e-12);
  for (int d = 0; d < 3; ++d) {
    EXPECT_DOUBLE_EQ(req.start.position_m[d], at.position_m[d]);
    EXPECT_DOUBLE_EQ(req.start.velocity_mps[d], at.velocity_mps[d]);
    EXPECT_DOUBLE_EQ(req.start.acceleration_mps2[d], at.acceleration_mps2[d]);
  }
  EXPECT_DOUBLE_EQ(req.start_yaw_rad, at.yaw_rad);

  // 1 m to the side of the trajectory (and a velocity of its own, which is not taken).
  VehicleState off = late;
  off.position_m[1] += 1.0;
  off.velocity_mps[1] = 3.0;
  ps = plan_start(&mv, off, start_ns, 0.3, req);
  EXPECT_TRUE(ps.restart);
  EXPECT_NEAR(ps.deviation_m, 1.0, 1e-12);
  EXPECT_NEAR(req.start.position_m.x(), at.position_m[0], 1e-12);
  EXPECT_NEAR(req.start.position_m.y(), at.position_m[1] + 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(req.start.velocity_mps.y(), at.velocity_mps[1]);
  EXPECT_DOUBLE_EQ(req.start_yaw_rate_radps, at.yaw_rate_radps);
}

}  // namespace
}  // namespace apace::guidance

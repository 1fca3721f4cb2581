// BrakingStop, how apace-setpoint's hold stops a moving setpoint stream. Along a curved
// trajectory: every point on the path (plus the start offset), the speed falls by
// hold_deceleration_mps2 per second, the acceleration feed-forward is the rate of the emitted
// velocity, and it stands within the braking distance, then stays. Straight on: the exact
// constant-deceleration stop. A non-finite trajectory stands at once; nothing non-finite
// leaves.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "apace/planner/trajectory.hpp"
#include "apace/guidance/braking_stop.hpp"
#include "apace/guidance/trajectory_sampler.hpp"
#include "support/guidance_trajectory.hpp"

namespace apace::guidance {
namespace {

constexpr double kDecel = 3.0;
constexpr double kDt = 0.01;

// Control points on a quarter circle of radius 3 m, 0.25 s apart: about 1.6 m/s.
test::TestTrajectory arc() {
  Trajectory tr;
  PositionSpline::ControlPoints q(3, 14);
  YawSpline::ControlPoints y(1, 14);
  for (int i = 0; i < 14; ++i) {
    const double a = 0.13 * i;
    q.col(i) = Eigen::Vector3d(3.0 * std::sin(a), 3.0 * (1.0 - std::cos(a)), 1.0);
    y(0, i) = a;
  }
  tr.position = PositionSpline(q, 0.25);
  tr.yaw = YawSpline(y, 0.25);
  test::TestTrajectory m = test::trajectory_of(tr, 0, 0, 1);
  EXPECT_TRUE(well_formed(m));
  return m;
}

double norm(const double v[3]) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

// Distance from p to the trajectory's path (dense samples).
double distance_to_path(const TrajectoryView& m, const double p[3]) {
  double best = std::numeric_limits<double>::infinity();
  for (double t = 0.0; t <= trajectory_duration_s(m); t += 1e-4) {
    const TrajectorySample s = sample_trajectory_at(m, t);
    const double d[3] = {p[0] - s.position_m[0], p[1] - s.position_m[1], p[2] - s.position_m[2]};
    best = std::fmin(best, norm(d));
  }
  return best;
}

TEST(BrakingStop, AlongTheTrajectoryStopsOnItsPathAtTheBoundedDeceleration) {
  const test::TestTrajectory m = arc();
  const TrajectorySample s0 = sample_trajectory_at(m, 0.6);
  const double v0 = norm(s0.velocity_mps);
  ASSERT_GT(v0, 1.0);
  BrakingStop b(kDecel);
  b.start_along(m, 0.6, s0.position_m, 0.0);
  ASSERT_TRUE(b.moving());
  double last_v[3] = {s0.velocity_mps[0], s0.velocity_mps[1], s0.velocity_mps[2]};
  double last_p[3] = {s0.position_m[0], s0.position_m[1], s0.position_m[2]};
  double travelled = 0.0;
  int steps = 0;
  TrajectorySample out;
  while (b.step(kDt, out)) {
    ++steps;
    ASSERT_LT(steps, 1000);
    EXPECT_LT(distance_to_path(m, out.position_m), 1e-4) << steps;
    const double speed = norm(out.velocity_mps), last_speed = norm(last_v);
    EXPECT_NEAR(last_speed - speed, kDecel * kDt, 0.02 * kDecel * kDt) << steps;
    if (steps > 1) {  // the feed-forward is the emitted velocity's rate
      for (int d = 0; d < 3; ++d) EXPECT_NEAR((out.velocity_mps[d] - last_v[d]) / kDt, out.acceleration_mps2[d], 0.05) << steps;
    }
    const double step[3] = {out.position_m[0] - last_p[0], out.position_m[1] - last_p[1], out.position_m[2] - last_p[2]};
    travelled += norm(step);
    for (int d = 0; d < 3; ++d) last_v[d] = out.velocity_mps[d], last_p[d] = out.position_m[d];
    EXPECT_TRUE(std::isfinite(out.yaw_rad) && std::isfinite(out.yaw_rate_radps));
  }
  EXPECT_NEAR(steps * kDt, v0 / kDecel, 2 * kDt);
  EXPECT_NEAR(travelled, v0 * v0 / (2 * kDecel), 0.02);
  EXPECT_EQ(norm(out.velocity_mps), 0.0);
  EXPECT_EQ(norm(out.acceleration_mps2), 0.0);
  const double stood[3] = {out.position_m[0], out.position_m[1], out.position_m[2]};
  EXPECT_FALSE(b.step(kDt, out));
  for (int d = 0; d < 3; ++d) EXPECT_EQ(out.position_m[d], stood[d]);
}

TEST(BrakingStop, KeepsTheStartOffsetFromThePath) {
  const test::TestTrajectory m = arc();
  const TrajectorySample s0 = sample_trajectory_at(m, 0.6);
  const double start[3] = {s0.position_m[0], s0.position_m[1], s0.position_m[2] + 0.4};
  BrakingStop b(kDecel);
  b.start_along(m, 0.6, start, 0.0);
  TrajectorySample out;
  while (b.step(kDt, out)) EXPECT_NEAR(out.position_m[2], 1.4, 1e-9);
  EXPECT_NEAR(out.position_m[2], 1.4, 1e-9);
}

TEST(BrakingStop, StraightOnIsTheConstantDecelerationStop) {
  const double p0[3] = {1.0, 2.0, 1.5}, v0[3] = {1.2, -1.6, 0.0};  // 2 m/s
  BrakingStop b(kDecel);
  b.start_straight(p0, v0, 0.3);
  TrajectorySample out;
  int steps = 0;
  while (b.step(kDt, out)) {
    ++steps;
    EXPECT_NEAR(out.acceleration_mps2[0], -kDecel * 0.6, 1e-12);
    EXPECT_NEAR(out.acceleration_mps2[1], kDecel * 0.8, 1e-12);
    EXPECT_EQ(out.yaw_rad, 0.3);
  }
  // v²/2a; the last step's speed is cut at zero inside it, which adds under a·dt²/2.
  const double d = 4.0 / (2 * kDecel);
  EXPECT_NEAR(out.position_m[0], 1.0 + 0.6 * d, kDecel * kDt * kDt / 2);
  EXPECT_NEAR(out.position_m[1], 2.0 - 0.8 * d, kDecel * kDt * kDt / 2);
  EXPECT_EQ(out.position_m[2], 1.5);
  EXPECT_EQ(steps, 66);  // 2 m/s at 0.03 m/s per step: 66 moving steps, the 67th stands
}

TEST(BrakingStop, StandingOrNonFiniteInputStandsAtTheStart) {
  const double p0[3] = {1.0, 2.0, 1.5}, still[3] = {0.0, 0.0, 0.0};
  BrakingStop b(kDecel);
  b.start_straight(p0, still, 0.0);
  EXPECT_FALSE(b.moving());
  TrajectorySample out;
  EXPECT_FALSE(b.step(kDt, out));
  EXPECT_EQ(out.position_m[0], 1.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double bad_v[3] = {nan, 0.0, 0.0};
  b.start_straight(p0, bad_v, 0.0);
  EXPECT_FALSE(b.step(kDt, out));
  EXPECT_EQ(out.position_m[0], 1.0);
  test::TestTrajectory m = arc();
  m.position_m[3 * 3] = nan;
  b.start_along(m, 0.6, p0, 0.0);
  b.step(kDt, out);
  for (int d = 0; d < 3; ++d) EXPECT_TRUE(std::isfinite(out.position_m[d]) && std::isfinite(out.velocity_mps[d]));
  EXPECT_EQ(out.position_m[1], 2.0);
}

}  // namespace
}  // namespace apace::guidance

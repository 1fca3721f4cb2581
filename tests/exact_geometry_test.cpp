// Exact scenario geometry (modules/scenario) and the exact-geometry validator
// (modules/validation): distances against brute force, and plans judged on what is there.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "apace/core/rng.hpp"
#include "apace/planner/planning_world.hpp"
#include "apace/scenario/exact_geometry.hpp"
#include "apace/validation/exact_validation.hpp"

namespace apace {
namespace {

// Brute force: the nearest of many points sampled on the box's surface (outside) or the depth
// to the nearest face (inside).
double brute_box_distance(const BoxObstacle& b, const Eigen::Vector3d& p) {
  const double c = std::cos(b.yaw_rad), s = std::sin(b.yaw_rad);
  const Eigen::Vector3d d = p - b.center_m;
  const Eigen::Vector3d local(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
  const Eigen::Vector3d h = 0.5 * b.size_m;
  if ((local.cwiseAbs() - h).maxCoeff() < 0.0) return (local.cwiseAbs() - h).maxCoeff();
  double best = 1e9;
  constexpr int n = 40;
  for (int a = 0; a < 3; ++a) {
    for (const double side : {-1.0, 1.0}) {
      for (int i = 0; i <= n; ++i) {
        for (int j = 0; j <= n; ++j) {
          Eigen::Vector3d q;
          q[a] = side * h[a];
          q[(a + 1) % 3] = (2.0 * i / n - 1.0) * h[(a + 1) % 3];
          q[(a + 2) % 3] = (2.0 * j / n - 1.0) * h[(a + 2) % 3];
          best = std::min(best, (local - q).norm());
        }
      }
    }
  }
  return best;
}

TEST(ExactGeometry, BoxDistanceMatchesBruteForceInsideAndOutside) {
  Rng rng(7);
  for (int trial = 0; trial < 40; ++trial) {
    BoxObstacle b;
    b.center_m = Eigen::Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(0, 2));
    b.size_m = Eigen::Vector3d(rng.uniform(0.1, 2), rng.uniform(0.1, 2), rng.uniform(0.1, 2));
    b.yaw_rad = rng.uniform(-M_PI, M_PI);
    const Eigen::Vector3d p = b.center_m + Eigen::Vector3d(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2));
    const double exact = box_signed_distance(b, p);
    // The surface grid is 1/40 of an edge: within half a cell diagonal of the true value.
    EXPECT_NEAR(exact, brute_box_distance(b, p), 0.04 * b.size_m.maxCoeff()) << trial;
    if (exact < 0.0) {
      EXPECT_NEAR(exact, brute_box_distance(b, p), 1e-12);
    }
  }
}

Scenario room_with_box(const BoxObstacle& box) {
  Scenario s;
  s.world_min_m = Eigen::Vector3d(0, 0, 0);
  s.world_max_m = Eigen::Vector3d(10, 6, 3);
  s.resolution_m = 0.1;
  s.obstacles = {box};
  return s;
}

TEST(ExactGeometry, NearestIsTheClosestOfWallsAndBoxes) {
  BoxObstacle b;
  b.name = "crate";
  b.center_m = Eigen::Vector3d(5, 3, 1);
  b.size_m = Eigen::Vector3d(1, 1, 2);
  const ExactGeometry g(room_with_box(b));
  const NearestObstacle near_box = g.nearest(Eigen::Vector3d(6.0, 3.0, 1.0));
  EXPECT_NEAR(near_box.distance_m, 0.5, 1e-12);
  EXPECT_EQ(g.obstacle_name(near_box.obstacle), "crate");
  const NearestObstacle near_wall = g.nearest(Eigen::Vector3d(0.2, 3.0, 1.5));
  EXPECT_NEAR(near_wall.distance_m, 0.2, 1e-12);
  EXPECT_EQ(g.obstacle_name(near_wall.obstacle), "walls");
  EXPECT_LT(g.distance(Eigen::Vector3d(11, 3, 1)), 0.0);  // outside the world
  EXPECT_LT(g.distance(b.center_m), 0.0);                 // inside the box
}

// From a to b at rest at both ends in duration_s (a smootherstep along the line: top speed
// 1.875 |b - a| / T, top acceleration 5.77 |b - a| / T^2), the yaw turning at a constant rate.
Trajectory straight(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double duration_s, double yaw_rate = 0.0) {
  const double dt = 0.05;
  const int n = static_cast<int>(std::ceil(duration_s / dt)) + 3;
  PositionSpline::ControlPoints ctrl(3, n);
  YawSpline::ControlPoints yaw(1, n);
  for (int i = 0; i < n; ++i) {
    const double u = std::clamp(static_cast<double>(i - 1) / (n - 3), 0.0, 1.0);
    ctrl.col(i) = a + (b - a) * (u * u * u * (10.0 - 15.0 * u + 6.0 * u * u));
    yaw(0, i) = yaw_rate * dt * i;
  }
  return {PositionSpline(ctrl, dt), YawSpline(yaw, dt)};
}

PlanRequest request_for(const Trajectory& t) {
  PlanRequest r;
  r.start.position_m = t.position.position(0.0);
  r.start.velocity_mps = t.position.velocity(0.0);
  r.start.acceleration_mps2 = t.position.acceleration(0.0);
  r.goal_m = t.position.position(t.position.duration());
  return r;
}

TEST(ExactValidation, CatchesAThinBoxTheCentreRasterizedEsdfMisses) {
  BoxObstacle sheet;  // 4 cm thick: between voxel centres at 0.1 m
  sheet.name = "sheet";
  sheet.center_m = Eigen::Vector3d(5.0, 3.0, 1.5);
  sheet.size_m = Eigen::Vector3d(0.04, 6.0, 3.0);
  const Scenario s = room_with_box(sheet);
  OccupancyGrid centres(s.world_min_m, s.world_max_m, s.resolution_m);
  centres.add_box(sheet.center_m, sheet.size_m, 0.0);
  const Esdf by_centres(centres);
  const Trajectory through = straight({2.0, 3.0, 1.5}, {8.0, 3.0, 1.5}, 6.0);
  EXPECT_GT(measure_trajectory(through, by_centres, 0.01).min_clearance_m, 0.3);  // the centre map sees nothing

  ExactLimits limits;
  const ExactValidation v = validate_exact(through, ExactGeometry(s), limits, request_for(through));
  EXPECT_FALSE(v.valid);
  EXPECT_LT(v.min_clearance_exact_m, 0.0);
  EXPECT_EQ(v.nearest_obstacle, "sheet");
  ASSERT_FALSE(v.violations.empty());
  EXPECT_NE(v.violations.front().find("near sheet"), std::string::npos) << v.violations.front();

  // The planner's map covers the sheet, so its own validation refuses the same curve.
  auto world = build_world(s);
  ASSERT_TRUE(world);
  EXPECT_LT(measure_trajectory(through, world->esdf, 0.01, 0.3).min_clearance_m, 0.3);
}

TEST(ExactValidation, JudgesSpeedAccelerationAndYawRate) {
  BoxObstacle far;
  far.center_m = Eigen::Vector3d(5.0, 5.5, 0.3);
  far.size_m = Eigen::Vector3d(0.5, 0.5, 0.5);
  const ExactGeometry g(room_with_box(far));
  ExactLimits limits;
  limits.v_max_mps = 2.0;
  const Trajectory ok = straight({2.0, 2.0, 1.5}, {8.0, 2.0, 1.5}, 6.0, 0.5);
  const ExactValidation good = validate_exact(ok, g, limits, request_for(ok));
  EXPECT_TRUE(good.valid) << (good.violations.empty() ? "" : good.violations.front());
  EXPECT_NEAR(good.min_clearance_exact_m, 1.5, 1e-6);  // the floor and ceiling, 1.5 m away
  EXPECT_NEAR(good.max_speed_mps, 1.875, 0.01);

  const Trajectory fast = straight({2.0, 2.0, 1.5}, {8.0, 2.0, 1.5}, 3.0);
  const ExactValidation too_fast = validate_exact(fast, g, limits, request_for(fast));
  EXPECT_FALSE(too_fast.valid);
  EXPECT_NEAR(too_fast.max_speed_mps, 1.875 * 6.0 / 3.0, 0.05);

  const Trajectory jerky = straight({2.0, 2.0, 1.5}, {3.0, 2.0, 1.5}, 1.2);  // 1.56 m/s, 4 m/s^2
  const ExactValidation too_hard = validate_exact(jerky, g, limits, request_for(jerky));
  EXPECT_FALSE(too_hard.valid);
  EXPECT_LT(too_hard.max_speed_mps, limits.v_max_mps);
  ASSERT_EQ(too_hard.violations.size(), 1u);
  EXPECT_NE(too_hard.violations.front().find("acceleration"), std::string::npos);

  PlanRequest elsewhere = request_for(ok);
  elsewhere.start.velocity_mps = Eigen::Vector3d(1.0, 0.0, 0.0);  // a mid-flight start the plan ignores
  const ExactValidation ignored = validate_exact(ok, g, limits, elsewhere);
  EXPECT_FALSE(ignored.valid);
  ASSERT_FALSE(ignored.violations.empty());
  EXPECT_NE(ignored.violations.front().find("start state"), std::string::npos);

  const Trajectory spinning = straight({2.0, 2.0, 1.5}, {8.0, 2.0, 1.5}, 6.0, 3.0);
  const ExactValidation spin = validate_exact(spinning, g, limits, request_for(spinning));
  EXPECT_FALSE(spin.valid);
  ASSERT_FALSE(spin.violations.empty());
  EXPECT_NE(spin.violations.back().find("yaw rate"), std::string::npos);
}

TEST(ExactValidation, AStartNearAWallRelaxesTheClearanceOnlyNearIt) {
  BoxObstacle far;
  far.center_m = Eigen::Vector3d(5.0, 5.5, 0.3);
  far.size_m = Eigen::Vector3d(0.5, 0.5, 0.5);
  const ExactGeometry g(room_with_box(far));
  ExactLimits limits;
  limits.min_clearance_m = 0.4;
  // Leaving the y = 0 wall straight out from 0.35 m: the start relaxes 0.4 m to
  // 0.9 x (0.35 - 0.173) there, rising a metre per metre away, and the flight keeps that.
  const Trajectory leaving = straight({2.0, 0.35, 1.5}, {2.0, 3.0, 1.5}, 4.0);
  const ExactValidation l = validate_exact(leaving, g, limits, request_for(leaving));
  EXPECT_NEAR(l.required_clearance_m, 0.9 * (0.35 - std::sqrt(3.0) * 0.1), 1e-4);
  EXPECT_TRUE(l.valid) << (l.violations.empty() ? "" : l.violations.front());
  // Arriving at a goal 5 cm from the wall, straight in, on a 2 cm map: relaxed near the goal.
  limits.map_resolution_m = 0.02;
  const Trajectory arriving = straight({2.0, 3.0, 1.5}, {2.0, 0.05, 1.5}, 4.0);
  const ExactValidation a = validate_exact(arriving, g, limits, request_for(arriving));
  EXPECT_NEAR(a.required_clearance_m, 0.9 * (0.05 - std::sqrt(3.0) * 0.02), 1e-4);
  EXPECT_TRUE(a.valid) << (a.violations.empty() ? "" : a.violations.front());
  // Flying along the wall at 0.3-0.35 m for 6 m: the relaxation of its ends does not reach
  // the middle, where 0.4 m is asked.
  limits.map_resolution_m = 0.1;
  const Trajectory along_wall = straight({2.0, 0.35, 1.5}, {8.0, 0.3, 1.5}, 6.0);
  const ExactValidation v = validate_exact(along_wall, g, limits, request_for(along_wall));
  EXPECT_NEAR(v.required_clearance_m, 0.9 * (0.3 - std::sqrt(3.0) * 0.1), 1e-6);  // the goal is the nearer end
  EXPECT_FALSE(v.valid);
  ASSERT_FALSE(v.violations.empty());
  EXPECT_NE(v.violations.front().find("< 0.4 m"), std::string::npos) << v.violations.front();
  EXPECT_LT(v.min_clearance_margin_m, -0.05);
  // 5 cm is within the 10 cm map's error: no clearance can be asked at that end.
  const Trajectory closer = straight({2.0, 3.0, 1.5}, {2.0, 0.05, 1.5}, 4.0);
  EXPECT_EQ(validate_exact(closer, g, limits, request_for(closer)).required_clearance_m, 0.0);
}

TEST(ClearanceRequirement, RelaxedOnlyNearTheEndsRisingAMetrePerMetre) {
  const auto r = ClearanceRequirement::around(0.4, Eigen::Vector3d(0, 0, 0), 0.1, Eigen::Vector3d(10, 0, 0), 0.5);
  EXPECT_TRUE(r.relaxed());
  EXPECT_DOUBLE_EQ(r.lowest(), 0.1);
  EXPECT_DOUBLE_EQ(r.at(Eigen::Vector3d(0, 0, 0)), 0.1);
  EXPECT_DOUBLE_EQ(r.at(Eigen::Vector3d(0.2, 0, 0)), 0.1 + 0.2);
  EXPECT_DOUBLE_EQ(r.at(Eigen::Vector3d(0, 0.5, 0)), 0.4);
  EXPECT_DOUBLE_EQ(r.at(Eigen::Vector3d(10, 0, 0)), 0.4);  // the goal's 0.5 m is no relaxation
  EXPECT_FALSE(ClearanceRequirement::everywhere(0.3).relaxed());
  EXPECT_DOUBLE_EQ(ClearanceRequirement::everywhere(0.3).at(Eigen::Vector3d(1, 2, 3)), 0.3);
  EXPECT_DOUBLE_EQ(ClearanceRequirement::around(0.4, Eigen::Vector3d::Zero(), -1.0, Eigen::Vector3d::Ones(), 1.0).lowest(),
                   0.0);  // a floor is never negative
}

}  // namespace
}  // namespace apace

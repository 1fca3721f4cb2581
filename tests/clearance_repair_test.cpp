// Clearance repair and local relaxation in the position stage: a fast slalom whose first
// optimizations cut past a pillar is repaired by flying it slower; a start beside a wall
// relaxes the clearance only on the way out, and the plan is valid on the exact geometry.
#include <gtest/gtest.h>

#include <string>

#include "apace/planner/planner.hpp"
#include "apace/scenario/exact_geometry.hpp"
#include "apace/worlds/world_generator.hpp"
#include "support/plan_exact.hpp"

namespace apace {
namespace {

using Planned = testing::PlannedExact;

Planned plan(const Scenario& s, const PlannerConfig& config, const std::string& planner = "pag") {
  return testing::plan_exact(s, config, planner);
}

TEST(ClearanceRepair, ASlalomCutPastAPillarIsFlownSlowerInstead) {
  // Slalom seed 1: 5.5 m/s between pillars. Within the speed and acceleration limits the
  // optimizer cannot turn tightly enough at the initial timing: 0.14 m of 0.3 m clearance even
  // with the collision term 16 x stiffer.
  const auto world = generate_world(WorldFamily::kSlalom, 1);
  ASSERT_TRUE(world) << world.error().message;
  PlannerConfig no_repair = testing::iteration_budgets_only();
  no_repair.position.max_clearance_stretches = 0;
  const Planned cut = plan(world->scenario, no_repair);
  EXPECT_EQ(cut.result.summary.status, ErrorCode::kInfeasible) << cut.result.summary.message;

  const Planned repaired = plan(world->scenario, testing::iteration_budgets_only());
  ASSERT_TRUE(repaired.result.ok()) << repaired.result.summary.message;
  EXPECT_GE(repaired.result.summary.time_reallocations, 1);
  EXPECT_TRUE(repaired.exact.valid) << (repaired.exact.violations.empty() ? "" : repaired.exact.violations.front());
  EXPECT_GE(repaired.exact.min_clearance_exact_m, 0.3);
}

// A 16 x 8 x 3 m room with a wall box along y in [2, 2.4] from x = 2 to 10.
Scenario room_with_wall() {
  Scenario s;
  s.name = "wall";
  s.world_min_m = Eigen::Vector3d(0, 0, 0);
  s.world_max_m = Eigen::Vector3d(16, 8, 3);
  s.resolution_m = 0.1;
  BoxObstacle wall;
  wall.name = "wall";
  wall.center_m = Eigen::Vector3d(6.0, 2.2, 1.5);
  wall.size_m = Eigen::Vector3d(8.0, 0.4, 3.0);
  s.obstacles = {wall};
  s.v_max_mps = 2.0;
  s.a_max_mps2 = 2.5;
  s.start_position_m = Eigen::Vector3d(5.0, 2.58, 1.5);  // 0.18 m from the wall's face
  s.goal_position_m = Eigen::Vector3d(14.0, 6.0, 1.5);
  return s;
}

TEST(LocalRelaxation, AStartBesideAWallRelaxesTheClearanceOnlyOnTheWayOut) {
  const Scenario s = room_with_wall();
  for (const char* planner : {"pag", "apace"}) {
    const Planned p = plan(s, testing::iteration_budgets_only(), planner);
    ASSERT_TRUE(p.result.ok()) << planner << ": " << p.result.summary.message;
    bool warned = false;
    for (const std::string& w : p.result.summary.warnings) warned |= w.find("relaxed") != std::string::npos;
    EXPECT_TRUE(warned) << planner;
    // Valid on the exact geometry with the local requirement: 0.3 m everywhere except within
    // 0.3 m of the start, where it may fall to about 0.9 x 0.18 m less the map's error.
    EXPECT_TRUE(p.exact.valid) << planner << ": " << (p.exact.violations.empty() ? "" : p.exact.violations.front());
    EXPECT_LT(p.exact.required_clearance_m, 0.15);
    const Trajectory& t = p.result.trajectory;
    const ExactGeometry geometry(s);
    for (double time = 0.0; time <= t.duration_s(); time += 0.01) {
      const Eigen::Vector3d q = t.position.position(time);
      if ((q - s.start_position_m).norm() > 0.35) {
        EXPECT_GE(geometry.distance(q), 0.3) << planner << " t " << time;
      }
    }
  }
}

}  // namespace
}  // namespace apace

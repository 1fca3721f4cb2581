// The paper's time (agility) term: with position.w_time > 0 a valid position trajectory is
// re-optimized once with the knot span free, so a flight the front end timed cautiously comes
// back shorter, still valid on the exact geometry and within the limits, with its start state
// kept; a pass that is not valid or not faster is dropped.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <utility>

#include "apace/planner/planner.hpp"
#include "apace/scenario/exact_geometry.hpp"
#include "apace/worlds/world_generator.hpp"
#include "support/plan_exact.hpp"

namespace apace {
namespace {

using Planned = testing::PlannedExact;

Planned plan(const Scenario& s, const PlannerConfig& config, const std::string& planner) {
  return testing::plan_exact(s, config, planner);
}

PlannerConfig with_time_weight(double w) {
  PlannerConfig c = testing::iteration_budgets_only();
  c.position.w_time = w;
  return c;
}

TEST(AgilityTerm, FreeKnotSpanShortensTheFlightWithinTheLimitsAndNeverSlowsIt) {
  const std::pair<WorldFamily, std::uint64_t> worlds[] = {
      {WorldFamily::kBoxPiles, 3}, {WorldFamily::kRoomsDoors, 5}, {WorldFamily::kSlalom, 6}, {WorldFamily::kPillarForest, 1}};
  int mid_flight = 0;
  for (const auto& [family, seed] : worlds) {
    const auto world = generate_world(family, seed);
    ASSERT_TRUE(world) << world.error().message;
    const Scenario& s = world->scenario;
    mid_flight += s.start_velocity_mps.isZero(0.0) ? 0 : 1;
    for (const char* planner : {"pag", "apace"}) {
      const Planned fixed = plan(s, with_time_weight(0.0), planner);
      const Planned agile = plan(s, with_time_weight(5.0), planner);
      ASSERT_TRUE(fixed.result.ok()) << s.name << " " << planner << ": " << fixed.result.summary.message;
      ASSERT_TRUE(agile.result.ok()) << s.name << " " << planner << ": " << agile.result.summary.message;
      EXPECT_TRUE(agile.exact.valid) << s.name << " " << planner << ": "
                                     << (agile.exact.violations.empty() ? "" : agile.exact.violations.front());
      const double t_fixed = fixed.result.trajectory.duration_s(), t_agile = agile.result.trajectory.duration_s();
      EXPECT_LE(t_agile, t_fixed) << s.name << " " << planner << ": a slower pass is not kept";
      // Box piles and rooms: the front end's pace is cautious there (both planners 7-9 % faster).
      if (family == WorldFamily::kBoxPiles || family == WorldFamily::kRoomsDoors) {
        EXPECT_LT(t_agile, 0.97 * t_fixed) << s.name << " " << planner;
        EXPECT_NE(agile.result.trajectory.position.dt(), fixed.result.trajectory.position.dt());
      }
      const PositionSpline& p = agile.result.trajectory.position;
      const StartState& start = agile.request.start;
      EXPECT_LT((p.position(0.0) - start.position_m).norm(), 1e-9);
      EXPECT_LT((p.velocity(0.0) - start.velocity_mps).norm(), 1e-9);
      EXPECT_LT((p.acceleration(0.0) - start.acceleration_mps2).norm(), 1e-8);
    }
  }
  EXPECT_GE(mid_flight, 1) << "the start-state checks need a start in mid-flight";
}

}  // namespace
}  // namespace apace

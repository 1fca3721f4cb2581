// The planners' promise on worlds they have never seen: a plan returned ok is valid on the
// exact geometry (clearance against the real boxes and walls, speed, acceleration, yaw rate).
// Random families and seeds, with their random (often mid-flight) starts, on iteration
// budgets only. 200 worlds on the host; 20 under sanitizers and under qemu.
#include <gtest/gtest.h>

#include <string>

#include "apace/core/rng.hpp"
#include "apace/planner/planner_config.hpp"
#include "apace/planner/planning_world.hpp"
#include "apace/scenario/exact_geometry.hpp"
#include "apace/validation/exact_validation.hpp"
#include "apace/worlds/world_generator.hpp"

#ifndef APACE_TEST_EMULATOR
#define APACE_TEST_EMULATOR ""
#endif
#ifndef APACE_TEST_TIME_SCALE
#define APACE_TEST_TIME_SCALE 1
#endif

namespace apace {
namespace {

int world_count() {
  const bool slow = !std::string(APACE_TEST_EMULATOR).empty() || APACE_TEST_TIME_SCALE > 1;
  return slow ? 20 : 200;
}

TEST(WorldProperty, NoPlannerReturnsAnOkPlanThatIsInvalidOnTheExactGeometry) {
  const PlannerConfig config = iteration_budgets_only(PlannerConfig{});
  Rng rng(20261220);
  const auto families = all_families();
  int ok_plans = 0, failed_plans = 0;
  const int worlds = world_count();
  for (int w = 0; w < worlds; ++w) {
    const WorldFamily family = families[static_cast<size_t>(rng.below(families.size()))];
    const std::uint64_t seed = 1000 + rng.below(1'000'000);
    const auto gen = generate_world(family, seed);
    ASSERT_TRUE(gen) << gen.error().message;
    const auto world = build_world(gen->scenario);
    ASSERT_TRUE(world);
    const ExactGeometry exact(gen->scenario);
    const ExactLimits limits = exact_limits(config, gen->scenario);
    const PlanRequest request = scenario_request(gen->scenario);
    for (const char* name : {"pag", "apace"}) {
      auto planner = make_planner(name, *world, config);
      ASSERT_TRUE(planner);
      const PlanResult r = (*planner)->plan(request);
      if (!r.ok()) {
        ++failed_plans;
        continue;
      }
      ++ok_plans;
      const ExactValidation v = validate_exact(r.trajectory, exact, limits, request);
      EXPECT_TRUE(v.valid) << name << " on " << world_file_name(family, seed) << ": "
                           << (v.violations.empty() ? "" : v.violations.front());
    }
  }
  // The property must have been exercised: some plans succeed (the baseline fails many).
  EXPECT_GT(ok_plans, worlds / 4) << ok_plans << " ok, " << failed_plans << " failed";
  RecordProperty("ok_plans", ok_plans);
  RecordProperty("failed_plans", failed_plans);
}

}  // namespace
}  // namespace apace

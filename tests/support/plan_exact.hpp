#pragma once
// Plans a scenario's own request with a named planner and validates the result on the
// scenario's exact geometry and limits.
#include <string>

#include "apace/planner/planner.hpp"
#include "apace/planner/planning_world.hpp"
#include "apace/scenario/exact_geometry.hpp"
#include "apace/validation/exact_validation.hpp"
#include "support/planner_configs.hpp"

namespace apace::testing {

struct PlannedExact {
  PlanRequest request;
  PlanResult result;
  ExactValidation exact;  // only when the result has a trajectory
};

// Failures to build the world or the planner are test failures (EXPECT) and leave the
// result empty.
inline PlannedExact plan_exact(const Scenario& s, const PlannerConfig& config, const std::string& planner) {
  PlannedExact out;
  auto world = build_world(s);
  EXPECT_TRUE(world);
  if (!world) return out;
  auto p = make_planner(planner, *world, config);
  EXPECT_TRUE(p);
  if (!p) return out;
  out.request = request_for(s);
  out.result = (*p)->plan(out.request);
  if (out.result.has_trajectory) {
    out.exact = validate_exact(out.result.trajectory, ExactGeometry(s), exact_limits(config, s), out.request);
  }
  return out;
}

}  // namespace apace::testing

#pragma once
// Planner configurations for tests: iteration budgets only (no wall-time limits, a far
// deadline), so results do not depend on the machine's speed, its load or a sanitizer.
#include "apace/planner/planner.hpp"
#include "apace/planner/planner_config.hpp"
#include "apace/scenario/scenario.hpp"

namespace apace::testing {

inline PlannerConfig iteration_budgets_only() { return apace::iteration_budgets_only(PlannerConfig{}); }

// The same for apace-plan --config.
inline const char* kIterationBudgetsOnlyYaml =
    "deadline_s: 600\n"
    "frontend: {max_time_s: 0}\n"
    "position: {max_time_s: 0}\n"
    "pag_yaw: {max_time_s: 0}\n"
    "apace: {search_max_time_s: 0, yaw_budget: {max_time_s: 0}}\n"
    "paw: {deadline_s: 600, max_time_s: 0}\n";

// The scenario's own request: from its start (at rest) to its goal.
inline PlanRequest request_for(const Scenario& s) { return scenario_request(s); }

}  // namespace apace::testing

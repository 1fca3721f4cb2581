#pragma once
// Planner parameters from YAML (config/planner.yaml documents every key). Every key is
// optional and defaults to PlannerConfig's value; unknown keys and out-of-range values are
// errors naming the key and the file.
#include <string>

#include "apace/core/error.hpp"
#include "apace/planner/planner.hpp"

namespace apace {

Result<PlannerConfig> load_planner_config(const std::string& path);
Result<PlannerConfig> parse_planner_config(const std::string& text, const std::string& source_name);

// `config` with every wall-time limit removed and far deadlines: results then depend only on
// the input, not on the machine's speed or load (deterministic replay, evaluation, tests).
PlannerConfig iteration_budgets_only(PlannerConfig config);

}  // namespace apace

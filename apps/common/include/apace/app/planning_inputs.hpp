#pragma once
// What the planning tools (apace-plan, apace-profile) load before they plan: the scenario,
// the planner parameters and the planning world built from the scenario.
#include <memory>
#include <optional>
#include <string>

#include "apace/core/error.hpp"
#include "apace/planner/planner_config.hpp"
#include "apace/planner/planning_world.hpp"
#include "apace/scenario/scenario.hpp"

namespace apace {

struct PlanningInputs {
  Scenario scenario;
  PlannerConfig config;                   // the built-in defaults without a config file
  std::unique_ptr<PlanningWorld> world;   // on the heap: planners keep references to it
};

Result<PlanningInputs> load_planning_inputs(const std::string& scenario_path,
                                            const std::optional<std::string>& planner_config_path);

}  // namespace apace

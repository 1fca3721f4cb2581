#include "apace/app/planning_inputs.hpp"

namespace apace {

Result<PlanningInputs> load_planning_inputs(const std::string& scenario_path,
                                            const std::optional<std::string>& planner_config_path) {
  PlanningInputs in;
  auto scenario = load_scenario(scenario_path);
  if (!scenario) return Unexpected<Error>{scenario.error()};
  in.scenario = std::move(*scenario);
  if (planner_config_path) {
    auto loaded = load_planner_config(*planner_config_path);
    if (!loaded) return Unexpected<Error>{loaded.error()};
    in.config = *loaded;
  }
  auto world = build_world(in.scenario);
  if (!world) return Unexpected<Error>{world.error()};
  in.world = std::make_unique<PlanningWorld>(std::move(*world));
  return in;
}

}  // namespace apace

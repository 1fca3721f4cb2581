// apace-plan: plans one trajectory on a scenario file and reports it.
//   apace-plan --scenario FILE [--planner pag] [--out DIR] [--config FILE]
// Prints the plan summary as one JSON object on stdout; with --out also writes
// DIR/summary.json, DIR/trajectory.csv (100 Hz), DIR/scene.json and DIR/plot.png.
// The plan is judged against the scenario's exact geometry (min_clearance_exact_m, valid).
// Exit status: 0 planned and valid, 1 planning failed or the plan is invalid, 2 bad usage or input.
#include <filesystem>
#include <iostream>

#include "apace/app/cli.hpp"
#include "apace/app/plan_report.hpp"
#include "apace/app/planning_inputs.hpp"
#include "apace/planner/planner_config.hpp"
#include "apace/rt/tracing.hpp"
#include "apace/scenario/scenario.hpp"

namespace {

constexpr const char* kUsage =
    "usage: apace-plan --scenario FILE [--planner apace|paw|pag] [--out DIR] [--config FILE] [--no-plot]\n"
    "  --scenario FILE   scenario YAML (see scenarios/README.md)\n"
    "  --planner NAME    apace (perception-aware, default), paw (perception-aware yaw only)\n"
    "                    or pag (perception-agnostic baseline)\n"
    "  --out DIR         write summary.json, trajectory.csv, scene.json and plot.png there\n"
    "  --config FILE     planner parameters YAML (see config/planner.yaml); defaults built in\n"
    "  --no-plot         skip plot.png\n"
    "Prints the plan summary as JSON on stdout. Exit 0 planned and valid on the exact geometry,\n"
    "1 planning failed or the plan is invalid (violations), 2 bad input.\n";

int fail(const std::string& what) {
  std::cerr << "apace-plan: " << what << "\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace apace;
  const CliSpec spec{"apace-plan", kUsage, {"--scenario", "--planner", "--out", "--config"}, {"--no-plot"}};
  int code = 0;
  install_lttng_tracing();  // plan and stage boundaries as LTTng events, when built in
  const auto args = parse_cli(argc, argv, spec, &code);
  if (!args) return code;
  if (!args->positional.empty()) return fail("unexpected argument '" + args->positional.front() + "' (see --help)");
  const auto scenario_path = args->get("--scenario");
  if (!scenario_path) return fail("--scenario FILE is required (see --help)");
  const std::string planner_name = args->get("--planner").value_or("apace");

  auto inputs = load_planning_inputs(*scenario_path, args->get("--config"));
  if (!inputs) return fail(inputs.error().message);
  const PlannerConfig& config = inputs->config;
  auto planner = make_planner(planner_name, *inputs->world, config);
  if (!planner) return fail(planner.error().message);

  const PlanRequest request = scenario_request(inputs->scenario);
  PlanResult result = (*planner)->plan(request);

  const auto out = args->get("--out");
  if (out) {
    std::error_code ec;
    std::filesystem::create_directories(*out, ec);
    if (ec) return fail("cannot create " + *out + ": " + ec.message());
  }
  if (out && result.has_trajectory) {
    if (auto s = write_trajectory_csv(*out + "/trajectory.csv", result.trajectory); !s) return fail(s.error().message);
    if (auto s = write_scene_json(*out + "/scene.json", inputs->scenario); !s) return fail(s.error().message);
    if (!args->has("--no-plot")) {
      if (auto s = render_plan_plot(*out, planner_name); !s) result.summary.warnings.push_back(s.error().message);
    }
  }
  PerceptionMetrics perception;
  ExactValidation exact;
  if (result.has_trajectory) {
    const GridLineOfSight line_of_sight(&inputs->world->esdf.grid());
    perception = measure_perception(result.trajectory, inputs->world->features_m, inputs->world->camera, &line_of_sight);
    exact = validate_exact(result.trajectory, ExactGeometry(inputs->scenario), exact_limits(config, inputs->scenario),
                           request);
  }
  const std::string summary = plan_summary_json(planner_name, result, result.has_trajectory ? &perception : nullptr,
                                                result.has_trajectory ? &exact : nullptr);
  if (out) {
    if (auto s = write_text_file(*out + "/summary.json", summary); !s) return fail(s.error().message);
  }
  std::cout << summary;
  if (!result.ok()) {
    std::cerr << "apace-plan: " << error_name(result.summary.status) << ": " << result.summary.message << "\n";
    return 1;
  }
  if (!exact.valid) {
    std::string why;
    for (const auto& v : exact.violations) why += (why.empty() ? "" : "; ") + v;
    std::cerr << "apace-plan: the plan is not valid on the exact geometry: " << why << "\n";
    return 1;
  }
  return 0;
}

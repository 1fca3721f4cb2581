// apace-profile: plan-time profile of the planners against the planning deadline.
//   apace-profile --scenario FILE [--log FILE.mcap [--ground-truth] [--log-even N] [--rt-config FILE]]
//                 [--planners pag,apace,paw] [--plans N] [--paw-plans N]
//                 [--config FILE] [--out DIR] [--compare BASE.json] [--threshold R] [--no-plot]
// With --log the plans cycle through the planning requests of the logged flight
// (apps/common/include/apace/app/log_requests.hpp) instead of the scenario's start -> goal;
// each request is planned once first, and those a planner cannot plan are listed with the
// planner's status (failed_requests) and left out of its timed plans.
// Prints one JSON object (per planner: plan-time and CPU-time p50/p90/p99/max, deadline
// misses, per-stage time and iterations, peak RSS); with --out also writes DIR/profile.json,
// DIR/plan_times.csv and DIR/profile.png (histograms with the deadline marked).
// Exit status: 0 measured (and no regression), 1 a regression beyond the threshold,
// 2 bad usage or input.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "apace/app/cli.hpp"
#ifdef APACE_PROFILE_LOG
#include "apace/app/log_requests.hpp"
#endif
#include "apace/app/plan_report.hpp"
#include "apace/app/planning_inputs.hpp"
#include "apace/app/profile.hpp"
#include "apace/planner/planner_config.hpp"
#include "apace/rt/tracing.hpp"
#include "apace/scenario/scenario.hpp"

namespace {

constexpr const char* kUsage =
    "usage: apace-profile --scenario FILE [--log FILE.mcap [--ground-truth] [--log-even N] [--rt-config FILE]\n"
    "                                           [--log-odometry-start]]\n"
    "                     [--planners pag,apace,paw] [--plans N] [--paw-plans N]\n"
    "                     [--config FILE] [--out DIR] [--compare BASE.json] [--threshold R] [--no-plot]\n"
    "  --scenario FILE     scenario YAML; plans its start -> goal request repeatedly\n"
    "  --log FILE.mcap     replan the planning requests of a logged flight (apace-record) in the\n"
    "                      scenario's world instead: at each logged planner attempt\n"
    "                      (rt/apace/planner/status, else trajectory) the start apace-planner used\n"
    "                      (its logged trajectory at t0, else the latest rt/apace/vio/odometry),\n"
    "                      goal = latest rt/apace/goal (else the scenario's); each request is planned\n"
    "                      once (failures listed per request in failed_requests), then the plans\n"
    "                      cycle through the ones that planned\n"
    "  --ground-truth      --log: start states from rt/apace/sim/ground_truth\n"
    "  --log-even N        --log: N requests evenly over the flight instead of the planner's times\n"
    "  --rt-config FILE    --log: the flight's process config (planner.expected_latency_s,\n"
    "                      max_start_deviation_m, goal_tolerance_m; default config/rt.yaml's values)\n"
    "  --log-odometry-start  --log: start every request from the odometry (zero acceleration)\n"
    "                      instead of the planner's trajectory (for comparison)\n"
    "  --planners LIST     comma-separated planners (default pag,apace)\n"
    "  --plans N           plans per planner after one warm-up plan (default 1000)\n"
    "  --paw-plans N       plans for the slow PAW baseline (default 20)\n"
    "  --config FILE       planner parameters YAML (see config/planner.yaml)\n"
    "  --out DIR           write profile.json, plan_times.csv and profile.png there\n"
    "  --compare BASE.json print current/base ratios; exit 1 if a judged figure (plan time\n"
    "                      p50/p90/p99, CPU time p50) grew by more than the threshold\n"
    "  --threshold R       allowed relative growth for --compare (default 0.2 = 20 %)\n"
    "  --no-plot           skip profile.png\n";

int fail(const std::string& what) {
  std::cerr << "apace-profile: " << what << "\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace apace;
  const CliSpec spec{"apace-profile",
                     kUsage,
                     {"--scenario", "--log", "--log-even", "--planners", "--plans", "--paw-plans", "--config", "--out",
                      "--compare", "--threshold", "--rt-config"},
                     {"--no-plot", "--ground-truth", "--log-odometry-start"}};
  int code = 0;
  install_lttng_tracing();
  const auto args = parse_cli(argc, argv, spec, &code);
  if (!args) return code;
  if (!args->positional.empty()) return fail("unexpected argument '" + args->positional.front() + "' (see --help)");
  const auto scenario_path = args->get("--scenario");
  if (!scenario_path) return fail("--scenario FILE is required (see --help)");
  int plans = 1000, paw_plans = 20;
  if (auto v = args->get("--plans"); v && !parse_count(*v, 1, 1000000, &plans)) return fail("--plans must be 1..1000000");
  if (auto v = args->get("--paw-plans"); v && !parse_count(*v, 1, 100000, &paw_plans)) {
    return fail("--paw-plans must be 1..100000");
  }
  double threshold = 0.2;
  if (auto v = args->get("--threshold")) {
    char* end = nullptr;
    threshold = std::strtod(v->c_str(), &end);
    if (end == v->c_str() || *end != '\0' || !(threshold >= 0.0 && threshold <= 100.0)) {
      return fail("--threshold must be a number in [0, 100]");
    }
  }
  const std::vector<std::string> names = split_list(args->get("--planners").value_or("pag,apace"));
  if (names.empty()) return fail("--planners is empty");

  std::string base_json;
  if (auto base = args->get("--compare")) {
    std::ifstream in(*base);
    if (!in) return fail("cannot read " + *base);
    std::stringstream ss;
    ss << in.rdbuf();
    base_json = ss.str();
  }

  auto inputs = load_planning_inputs(*scenario_path, args->get("--config"));
  if (!inputs) return fail(inputs.error().message);
  const PlannerConfig& config = inputs->config;
  std::vector<PlanRequest> requests{scenario_request(inputs->scenario)};
  ProfileSource source;
  source.path = *scenario_path;
  bool check_requests = false;
  if (const auto log_path = args->get("--log")) {
#ifdef APACE_PROFILE_LOG
    LogRequestOptions options;
    options.ground_truth = args->has("--ground-truth");
    options.odometry_start = args->has("--log-odometry-start");
    if (auto v = args->get("--log-even")) {
      if (!parse_count(*v, 1, 1000000, &options.even_count)) return fail("--log-even must be 1..1000000");
      options.times = LogRequestTimes::kEven;
    }
    if (auto v = args->get("--rt-config")) {
      if (auto s = apply_process_config(*v, &options); !s) return fail(s.error().message);
    }
    auto log = log_plan_requests(*log_path, inputs->scenario.goal_position_m, options);
    if (!log) return fail(log.error().message);
    requests = log->plan_requests();
    source.kind = "log";
    source.path = *log_path;
    source.requests = static_cast<int>(requests.size());
    source.odometry_topic = log->odometry_topic;
    source.times = log->times;
    source.goal = log->goal;
    source.flight_s = log->flight_s;
    for (const LogRequest& q : log->requests) {
      source.request_time_s.push_back((static_cast<double>(q.log_time_ns) - static_cast<double>(log->first_odometry_log_ns)) * 1e-9);
      source.request_start.push_back(start_source_name(q.start_source));
      source.request_logged_status.push_back(q.logged_status);
    }
    check_requests = true;
    std::cerr << "apace-profile: " << *log_path << ": " << requests.size() << " planning requests from "
              << log->planning_times << " " << log->times << " times over " << log->flight_s << " s ("
              << log->odometry_topic << ", goal from the " << log->goal << "; skipped " << log->skipped_no_odometry
              << " before odometry, " << log->skipped_no_goal << " without a fly-to goal, " << log->skipped_at_goal
              << " at the goal; start from the logged trajectory " << log->from_trajectory << ", restart "
              << log->restarts << ", odometry " << log->from_odometry << ")\n";
#else
    return fail("--log " + *log_path + ": this build has no MCAP log support (hil/ needs Cyclone DDS)");
#endif
  } else if (args->has("--ground-truth") || args->get("--log-even") || args->get("--rt-config") ||
             args->has("--log-odometry-start")) {
    return fail("--ground-truth, --log-even, --rt-config and --log-odometry-start need --log FILE.mcap");
  }

  std::vector<PlannerProfile> profiles;
  for (const std::string& name : names) {
    auto planner = make_planner(name, *inputs->world, config);
    if (!planner) return fail(planner.error().message);
    const int n = name == "paw" ? paw_plans : plans;
    const double deadline = name == "paw" ? config.paw.deadline_s : config.deadline_s;
    std::cerr << "apace-profile: " << name << ": " << n << " plans\n";
    profiles.push_back(profile_planner(**planner, requests, n, deadline, check_requests));
    for (const FailedRequest& f : profiles.back().failed_requests) {
      const auto i = static_cast<std::size_t>(f.request);
      std::cerr << "apace-profile: " << name << ": request " << f.request << " (t = " << source.request_time_s[i]
                << " s, start from " << source.request_start[i] << ", speed " << f.start_velocity_mps.norm()
                << " m/s, " << f.goal_distance_m << " m to the goal) failed: " << f.status << ": " << f.message << "\n";
    }
  }

  JsonWriter json;
  write_profile_json(json, machine_info(), *scenario_path, source, profiles);
  const std::string text = json.str() + "\n";
  if (const auto out = args->get("--out")) {
    std::error_code ec;
    std::filesystem::create_directories(*out, ec);
    if (ec) return fail("cannot create " + *out + ": " + ec.message());
    if (auto s = write_text_file(*out + "/profile.json", text); !s) return fail(s.error().message);
    if (auto s = write_text_file(*out + "/plan_times.csv", profile_samples_csv(profiles)); !s) return fail(s.error().message);
    if (!args->has("--no-plot")) {
      if (auto s = run_plot_script("plot_profile.py", {*out, std::to_string(config.deadline_s)}); !s) {
        std::cerr << "apace-profile: " << s.error().message << "\n";
      }
    }
  }
  std::cout << text;

  if (!base_json.empty()) {
    auto cmp = compare_profiles(base_json, text, threshold);
    if (!cmp) return fail(cmp.error().message);
    bool regressed = false;
    for (const FigureComparison& f : *cmp) {
      std::fprintf(stderr, "apace-profile: %-32s base %10.3f  now %10.3f  ratio %6.3f%s\n", f.figure.c_str(), f.base,
                   f.current, f.ratio, f.regressed ? "  REGRESSION" : (f.judged ? "" : "  (not judged)"));
      regressed = regressed || f.regressed;
    }
    if (regressed) {
      std::cerr << "apace-profile: regression beyond " << threshold * 100.0 << " %\n";
      return 1;
    }
  }
  return 0;
}

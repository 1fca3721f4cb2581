// apace-eval: closed-loop evaluation (paper Table I). For every planner and top speed it
// plans ONCE (PAW takes seconds per plan) and flies the plan --runs times; runs differ only by
// their noise seeds (vehicle disturbance, image noise), never by hand-picked settings.
//   apace-eval --scenario FILE [--planners pag,paw,apace] [--vmax 2,4] [--runs 10] [--seed S]
//              [--texture-seeds T1,T2,..] [--exposure-ms E] [--vo KIND] [--imu MODE] [--out DIR] [--jobs N] [--config FILE]
//              [--no-plot]
// Prints {"results": [...]} on stdout, progress on stderr. Exit 0 done, 1 a run could not be
// simulated, 2 bad usage or input.
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>

#include "apace/app/cli.hpp"
#include "apace/app/json_writer.hpp"
#include "apace/app/plan_report.hpp"
#include "apace/core/stopwatch.hpp"
#include "apace/hil/evaluation.hpp"
#include "apace/planner/planner_config.hpp"
#include "apace/scenario/scenario.hpp"

namespace {

constexpr const char* kUsage =
    "usage: apace-eval --scenario FILE [--planners pag,paw,apace] [--vmax 2,4] [--runs 10] [--seed S]\n"
    "                  [--texture-seeds T1,T2,..] [--exposure-ms E] [--vo KIND] [--imu MODE] [--out DIR] [--jobs N]\n"
    "                  [--config FILE] [--no-plot]\n"
    "  --scenario FILE     scenario YAML (see scenarios/README.md)\n"
    "  --planners LIST     comma-separated planners (default pag,paw,apace)\n"
    "  --vmax LIST         comma-separated top speeds in m/s (default: the scenario's v_max)\n"
    "  --runs N            seeded flights per planner and speed (default 10); one plan each\n"
    "  --seed S            base seed of the runs' noise (default 1)\n"
    "  --texture-seeds LIST  comma-separated scene texture seeds (default 1); every planner and\n"
    "                      speed is flown --runs times per texture seed (same plan, same run seeds)\n"
    "  --texture-seed T    the same as --texture-seeds T\n"
    "  --exposure-ms E     motion blur: exposure time centred on each frame (default 0: none)\n"
    "  --vo KIND           the estimator: window (default: the motion prior and the sliding-window\n"
    "                      bundle adjustment), prior (KLT guided and PnP gated by a constant-velocity\n"
    "                      prior, no back end) or frame_to_map (neither: the VO of Table I's first runs)\n"
    "  --imu MODE          the simulated IMU (hil/imu_sim.hpp): off (default, the paper's protocol), gyro\n"
    "                      (its rates turn the VO's prediction) or on (fused in the window's back end)\n"
    "  --out DIR           write table.md, results.json, per-run CSVs and plots there\n"
    "  --jobs N            runs simulated in parallel (default 1)\n"
    "  --config FILE       planner parameters YAML (see config/planner.yaml); default: the built-in\n"
    "                      parameters with iteration budgets only (plans independent of machine load)\n"
    "  --no-plot           skip the PNG plots\n"
    "Prints {\"results\": [...]} on stdout. Exit 0 done, 1 a run failed to simulate, 2 bad input.\n";

int fail(const std::string& what) {
  std::cerr << "apace-eval: " << what << "\n";
  return 2;
}

bool parse_double(const std::string& s, double* v) {
  char* end = nullptr;
  errno = 0;
  *v = std::strtod(s.c_str(), &end);
  return errno == 0 && end != s.c_str() && *end == '\0' && std::isfinite(*v);
}

bool parse_u64(const std::string& s, std::uint64_t* v) {
  if (s.empty() || s[0] == '-') return false;
  char* end = nullptr;
  errno = 0;
  *v = std::strtoull(s.c_str(), &end, 10);
  return errno == 0 && *end == '\0';
}

std::string speed_tag(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

struct Row {
  std::string planner;
  double vmax = 0;
  std::uint64_t texture_seed = 1;
  bool planned = false;
  std::string plan_status;
  double length_m = NAN, planning_time_s = NAN, eval_time_s = 0;
  std::vector<apace::RunResult> runs;
  apace::RunStatistics stats;
};

apace::Status write_run_csv(const std::string& path, const apace::RunResult& r) {
  std::string out = "t_s,x_true_m,y_true_m,z_true_m,x_est_m,y_est_m,z_est_m,error_m,yaw_true_rad,lost,tracked,matched,wrong_inliers,initializing\n";
  char line[400];
  for (const auto& s : r.samples) {
    std::snprintf(line, sizeof line, "%.3f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%d,%d,%d,%d,%d\n", s.t_s, s.p_true.x(),
                  s.p_true.y(), s.p_true.z(), s.p_est.x(), s.p_est.y(), s.p_est.z(), (s.p_est - s.p_true).norm(),
                  s.yaw_true_rad, s.lost ? 1 : 0, s.tracked, s.matched, s.wrong_inliers, s.initializing ? 1 : 0);
    out += line;
  }
  return apace::write_text_file(path, out);
}

std::string fmt(double v, const char* f = "%.2f") {
  if (!std::isfinite(v)) return "–";
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string markdown_table(const std::vector<Row>& rows, const std::string& scenario, int runs, bool seed_column) {
  std::string md = "# Table I reproduction: " + scenario + "\n\n";
  md += std::to_string(runs) + " seeded runs per row; one plan per planner and speed; GE and RMSE over the runs that "
        "did not fail (mean ± sample std). Fail: goal error > 10 m or VO lost > 1 s in one stretch.\n\n";
  md += std::string("| top speed | method | ") + (seed_column ? "texture seed | " : "") +
        "path (m) | plan time (s) | fail | GE (m) | RMSE (m) | wrong inliers | matched/frame | lost frames | rejected jumps | RPE 1 / 5 / 10 m | VO ms/frame front / back | NEES (≤ 99 %) |\n";
  md += std::string("|---|---|") + (seed_column ? "---|" : "") + "---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const Row& r : rows) {
    md += "| " + fmt(r.vmax, "%g") + " m/s | " + r.planner + " | " +
          (seed_column ? std::to_string(r.texture_seed) + " | " : std::string()) + fmt(r.length_m, "%.1f") + " | " +
          fmt(r.planning_time_s, "%.3f") + " | ";
    if (!r.planned) {
      md += "plan failed (" + r.plan_status + ") | | | | | | | | | |\n";
      continue;
    }
    md += std::to_string(r.stats.fail) + "/" + std::to_string(r.stats.runs) + " | " + fmt(r.stats.ge_avg_m) + " ± " +
          fmt(r.stats.ge_std_m) + " | " + fmt(r.stats.rmse_avg_m) + " ± " + fmt(r.stats.rmse_std_m) + " | " +
          fmt(100.0 * r.stats.wrong_inlier_share, "%.1f %%") + " | " + fmt(r.stats.mean_matched, "%.0f") + " | " +
          fmt(100.0 * r.stats.lost_share, "%.0f %%") + " | " + std::to_string(r.stats.rejected_jumps) + " | " +
          fmt(100.0 * r.stats.rpe_1m, "%.1f") + " / " + fmt(100.0 * r.stats.rpe_5m, "%.1f") + " / " +
          fmt(100.0 * r.stats.rpe_10m, "%.1f") + " % | " + fmt(r.stats.vo_front_ms, "%.1f") + " / " +
          fmt(r.stats.vo_back_ms, "%.1f") + " | " + fmt(r.stats.nees_mean, "%.1f") + " (" +
          fmt(100.0 * r.stats.nees_99_share, "%.0f %%") + ") |\n";
  }
  return md;
}

apace::Status run_plot(const std::string& dir) {
  const std::string python = apace::find_plot_python();
  if (python.empty()) return apace::make_error(apace::ErrorCode::kIoError, "plots skipped: no /usr/bin/python3 with matplotlib");
  const std::string script = std::string(APACE_SOURCE_DIR) + "/scripts/plot_eval.py";
  const pid_t pid = ::fork();
  if (pid < 0) return apace::make_error(apace::ErrorCode::kIoError, "plots skipped: fork failed");
  if (pid == 0) {
    ::execl(python.c_str(), python.c_str(), script.c_str(), dir.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return apace::make_error(apace::ErrorCode::kIoError, "plots: waitpid failed");
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) return apace::make_error(apace::ErrorCode::kIoError, "plot script failed");
  return {};
}

}  // namespace

int main(int argc, char** argv) {
  using namespace apace;
  const CliSpec spec{"apace-eval", kUsage,
                     {"--scenario", "--planners", "--vmax", "--runs", "--seed", "--texture-seed", "--texture-seeds",
                      "--exposure-ms", "--out", "--jobs", "--config", "--vo", "--imu"},
                     {"--no-plot"}};
  int code = 0;
  const auto args = parse_cli(argc, argv, spec, &code);
  if (!args) return code;
  if (!args->positional.empty()) return fail("unexpected argument '" + args->positional.front() + "' (see --help)");
  const auto scenario_path = args->get("--scenario");
  if (!scenario_path) return fail("--scenario FILE is required (see --help)");
  auto scenario = load_scenario(*scenario_path);
  if (!scenario) return fail(scenario.error().message);

  const std::vector<std::string> planners = split_list(args->get("--planners").value_or("pag,paw,apace"));
  if (planners.empty()) return fail("--planners: empty list");
  std::vector<double> speeds;
  for (const std::string& s : split_list(args->get("--vmax").value_or(speed_tag(scenario->v_max_mps)))) {
    double v = 0;
    if (!parse_double(s, &v) || v <= 0 || v > 20) return fail("--vmax: '" + s + "' is not a speed in (0, 20] m/s");
    speeds.push_back(v);
  }
  if (speeds.empty()) return fail("--vmax: empty list");
  std::uint64_t runs = 10, seed = 1, jobs = 1;
  if (auto v = args->get("--runs"); v && (!parse_u64(*v, &runs) || runs < 1 || runs > 1000)) return fail("--runs: 1..1000");
  if (auto v = args->get("--seed"); v && !parse_u64(*v, &seed)) return fail("--seed: a non-negative integer");
  if (args->get("--texture-seed") && args->get("--texture-seeds")) return fail("--texture-seed and --texture-seeds: give one");
  std::vector<std::uint64_t> texture_seeds;
  const auto seeds_flag = args->get("--texture-seeds") ? "--texture-seeds" : "--texture-seed";
  for (const std::string& s : split_list(args->get(seeds_flag).value_or("1"))) {
    std::uint64_t t = 0;
    if (!parse_u64(s, &t)) return fail(std::string(seeds_flag) + ": '" + s + "' is not a non-negative integer");
    texture_seeds.push_back(t);
  }
  if (texture_seeds.empty()) return fail(std::string(seeds_flag) + ": empty list");
  double exposure_ms = 0;
  if (auto v = args->get("--exposure-ms"); v && (!parse_double(*v, &exposure_ms) || exposure_ms < 0 || exposure_ms > 40)) {
    return fail("--exposure-ms: a time in [0, 40] ms");
  }
  if (auto v = args->get("--jobs"); v && (!parse_u64(*v, &jobs) || jobs < 1 || jobs > 64)) return fail("--jobs: 1..64");
  // Plans are part of the experiment, so by default they must not depend on the machine's
  // load: iteration budgets only (no wall-time limits, a far deadline). --config replaces this.
  PlannerConfig pconfig = iteration_budgets_only(PlannerConfig{});
  if (const auto cfg = args->get("--config")) {
    auto loaded = load_planner_config(*cfg);
    if (!loaded) return fail(loaded.error().message);
    pconfig = *loaded;
  }
  const auto out = args->get("--out");
  if (out) {
    std::error_code ec;
    std::filesystem::create_directories(*out + "/runs", ec);
    if (ec) return fail("cannot create " + *out + ": " + ec.message());
  }
  EvalConfig econfig;
  econfig.exposure_s = 1e-3 * exposure_ms;
  const std::string vo_kind = args->get("--vo").value_or("window");
  if (vo_kind == "frame_to_map") {
    econfig.vo.motion_prior = false;
    econfig.vo.bundle_adjustment = false;
  } else if (vo_kind == "prior") {
    econfig.vo.bundle_adjustment = false;
  } else if (vo_kind != "window") {
    return fail("--vo: 'window', 'prior' or 'frame_to_map', not '" + vo_kind + "'");
  }
  const std::string imu_kind = args->get("--imu").value_or("off");
  if (imu_kind == "gyro") {
    econfig.imu = EvalConfig::Imu::kGyro;
  } else if (imu_kind == "on") {
    if (vo_kind != "window") return fail("--imu on: needs --vo window (the back end fuses it)");
    econfig.imu = EvalConfig::Imu::kFused;
  } else if (imu_kind != "off") {
    return fail("--imu: 'off', 'gyro' or 'on', not '" + imu_kind + "'");
  }
  if (!(econfig.exposure_s < 1.0 / scenario->camera.rate_hz)) return fail("--exposure-ms: longer than one camera frame");

  Stopwatch total;
  std::vector<Row> rows;
  bool sim_error = false;
  for (double vmax : speeds) {
    Scenario sc = *scenario;
    sc.v_max_mps = vmax;
    auto world = build_world(sc);
    if (!world) return fail(world.error().message);
    for (const std::string& name : planners) {
      Row row;
      row.planner = name;
      row.vmax = vmax;
      auto planner = make_planner(name, *world, pconfig);
      if (!planner) return fail(planner.error().message);
      PlanRequest req;
      req.start.position_m = sc.start_position_m;
      req.start_yaw_rad = sc.start_yaw_rad;
      req.goal_m = sc.goal_position_m;
      std::cerr << "apace-eval: planning " << name << " at " << vmax << " m/s\n";
      const PlanResult plan = (*planner)->plan(req);
      row.planning_time_s = plan.summary.planning_time_s;
      row.plan_status = std::string(error_name(plan.summary.status));
      row.planned = plan.ok();
      if (!row.planned) {
        std::cerr << "apace-eval: " << name << " at " << vmax << " m/s: plan failed: " << plan.summary.message << "\n";
        rows.push_back(row);
        continue;
      }
      row.length_m = plan.summary.metrics.length_m;
      const std::string plan_tag = name + "_v" + speed_tag(vmax);
      if (out) {
        if (auto s = write_trajectory_csv(*out + "/" + plan_tag + "_plan.csv", plan.trajectory); !s) return fail(s.error().message);
      }
      const Row planned_row = row;
      for (const std::uint64_t texture_seed : texture_seeds) {
        row = planned_row;
        row.texture_seed = texture_seed;
        econfig.render.texture_seed = texture_seed;
        const std::string tag = texture_seeds.size() > 1 ? plan_tag + "_t" + std::to_string(texture_seed) : plan_tag;
        row.runs.resize(runs);
        std::vector<std::string> errors(runs);
        std::atomic<std::uint64_t> next{0};
        std::mutex log_mutex;
        Stopwatch sw;
        const auto worker = [&]() {
          for (std::uint64_t k = next++; k < runs; k = next++) {
            const std::uint64_t run_seed = seed * 1000003ULL + k;
            auto r = run_closed_loop(sc, plan.trajectory, econfig, run_seed);
            std::lock_guard<std::mutex> lock(log_mutex);
            if (!r) {
              errors[k] = r.error().message;
              std::cerr << "apace-eval: " << tag << " run " << k << ": " << r.error().message << "\n";
              continue;
            }
            row.runs[k] = std::move(*r);
            const RunResult& rr = row.runs[k];
            std::cerr << "apace-eval: " << tag << " run " << k << ": rmse " << rr.rmse_m << " m, ge " << rr.goal_error_m
                      << " m, max lost " << rr.max_lost_s << " s, rejected jumps " << rr.rejected_jumps << ", rpe 5 m " << 100.0 * rr.rpe_5m.mean_fraction << " %, init " << rr.init_s << " s, relocalized " << rr.relocalizations << ", back-end rejections " << rr.back_end_rejections
                      << (rr.fail ? " FAIL (" + rr.fail_reason + ")" : "")
                      << ", render " << rr.render_s << " s, vo " << rr.vo_s << " s\n";
          }
        };
        std::vector<std::thread> pool;
        for (std::uint64_t j = 1; j < jobs; ++j) pool.emplace_back(worker);
        worker();
        for (auto& t : pool) t.join();
        row.eval_time_s = sw.elapsed_s();
        for (const std::string& e : errors) {
          if (!e.empty()) sim_error = true;
        }
        if (sim_error) return (std::cerr << "apace-eval: a run could not be simulated\n", 1);
        row.stats = summarize_runs(row.runs);
        std::cerr << "apace-eval: " << tag << ": " << runs << " runs in " << row.eval_time_s << " s\n";
        if (out) {
          for (std::uint64_t k = 0; k < runs; ++k) {
            const std::string p = *out + "/runs/" + tag + "_run" + std::to_string(k) + ".csv";
            if (auto s = write_run_csv(p, row.runs[k]); !s) return fail(s.error().message);
          }
        }
        rows.push_back(std::move(row));
      }
    }
  }

  JsonWriter json;
  json.begin_object().key("results").begin_array();
  for (const Row& r : rows) {
    json.begin_object();
    json.field("planner", r.planner).field("vmax_mps", r.vmax).field("plan_status", r.plan_status);
    json.field("texture_seed", static_cast<long long>(r.texture_seed));
    json.field("length_m", r.length_m).field("planning_time_s", r.planning_time_s);
    json.field("fail", r.planned ? r.stats.fail : static_cast<int>(runs)).field("runs", static_cast<int>(runs));
    if (r.planned) {
      json.field("ge_avg_m", r.stats.ge_avg_m).field("ge_std_m", r.stats.ge_std_m);
      json.field("rmse_avg_m", r.stats.rmse_avg_m).field("rmse_std_m", r.stats.rmse_std_m);
    } else {  // nothing flown
      json.key("ge_avg_m").null().key("ge_std_m").null().key("rmse_avg_m").null().key("rmse_std_m").null();
    }
    if (r.planned) {
      json.field("wrong_inlier_share", r.stats.wrong_inlier_share).field("mean_matched", r.stats.mean_matched);
      json.field("lost_frame_share", r.stats.lost_share).field("rejected_jumps", r.stats.rejected_jumps);
      json.field("rpe_1m", r.stats.rpe_1m).field("rpe_5m", r.stats.rpe_5m).field("rpe_10m", r.stats.rpe_10m);
      json.field("vo_front_ms_per_frame", r.stats.vo_front_ms).field("vo_back_ms_per_frame", r.stats.vo_back_ms);
      json.field("vo_back_max_ms", r.stats.vo_back_max_ms).field("init_s", r.stats.init_s);
      json.field("relocalizations", r.stats.relocalizations).field("back_end_rejections", r.stats.back_end_rejections);
      json.field("position_nees_mean", r.stats.nees_mean).field("position_nees_99_share", r.stats.nees_99_share);
      json.field("eval_time_s", r.eval_time_s);
    } else {
      json.key("wrong_inlier_share").null().key("mean_matched").null().key("lost_frame_share").null();
      json.key("rejected_jumps").null().key("rpe_1m").null().key("rpe_5m").null().key("rpe_10m").null();
      json.key("vo_front_ms_per_frame").null().key("vo_back_ms_per_frame").null().key("vo_back_max_ms").null();
      json.field("eval_time_s", 0.0);
    }
    json.end_object();
  }
  json.end_array();
  json.key("texture_seeds").begin_array();
  for (const std::uint64_t t : texture_seeds) json.value(static_cast<long long>(t));
  json.end_array();
  json.field("seed", static_cast<long long>(seed)).field("exposure_ms", exposure_ms).field("vo", vo_kind).field("imu", imu_kind);
  json.field("total_time_s", total.elapsed_s());
  json.end_object();
  std::string text = json.str();
  if (text.empty() || text.back() != '\n') text += "\n";
  if (out) {
    if (auto s = write_text_file(*out + "/results.json", text); !s) return fail(s.error().message);
    if (auto s = write_text_file(*out + "/table.md", markdown_table(rows, scenario->name, static_cast<int>(runs), texture_seeds.size() > 1)); !s) {
      return fail(s.error().message);
    }
    if (auto s = write_scene_json(*out + "/scene.json", *scenario); !s) return fail(s.error().message);
    if (!args->has("--no-plot")) {
      if (auto s = run_plot(*out); !s) std::cerr << "apace-eval: " << s.error().message << "\n";
    }
  }
  std::cout << text;
  return 0;
}

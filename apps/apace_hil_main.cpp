// apace-hil: closed-loop hardware-in-the-loop runs of the whole flight stack, recorded to MCAP
// and reported (hil/include/apace/hil/hil_run.hpp, hil_report.hpp).
//   apace-hil sim --scenario FILE [--planner apace|paw|pag] [--vmax V] [--out DIR] [--timeout S]
//                 [--seed N] [--shm] [--domain N] [--config FILE] [--goal-tolerance M] [--schedule]
//   apace-hil replay FILE --report DIR [--rate R | --as-fast-as-possible] [--deterministic]
//                 [--timeout S] [--shm] [--domain N] [--config FILE] [--schedule]
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "apace/app/cli.hpp"
#include "apace/hil/hil_run.hpp"

namespace {
constexpr const char* kUsage =
    "usage: apace-hil sim --scenario FILE [--planner apace|paw|pag] [--vmax V] [--out DIR] [--timeout S]\n"
    "                     [--seed N] [--goal-tolerance M] [--no-resume] [--shm] [--domain N] [--config FILE]\n"
    "                     [--schedule]\n"
    "       apace-hil replay FILE --report DIR [--rate R | --as-fast-as-possible] [--deterministic]\n"
    "                     [--timeout S] [--shm] [--domain N] [--config FILE] [--schedule]\n"
    "  sim     closed loop: apace-sim (world + simulated autopilot on the Cyphal virtual bus), apace-vio,\n"
    "          apace-planner, apace-setpoint, recorded to DIR/run.mcap; flies the scenario's goal;\n"
    "          report in DIR (report.json, report.md, PNG plots). Default DIR: out/hil/<scenario>\n"
    "  replay  FILE's camera frames, ground truth and goal through apace-vio, apace-planner,\n"
    "          apace-setpoint (no simulator), recorded to DIR/replay.mcap; report in DIR\n"
    "  --planner M         apace (default), paw or pag\n"
    "  --vmax V            top speed in m/s (the scenario's limits.v_max_mps is replaced; default: its value)\n"
    "  --timeout S         sim: seconds from the goal to giving up (default 120); replay: for the whole replay\n"
    "  --seed N            sim.seed: vehicle disturbance and image noise (default 1)\n"
    "  --goal-tolerance M  at the goal: true position this close, slower than 0.2 m/s for 0.5 s (default 0.5)\n"
    "  --no-resume         sim: do not send the goal again after a failsafe hold (estimator lost, planner\n"
    "                      failure) once the estimator tracks again (default: up to 5 times, reported)\n"
    "  --config FILE       base process config (default: config/rt-hil.yaml of the source tree)\n"
    "  --domain N          DDS domain (default 1 + pid % 200)\n"
    "  --shm               flight processes over shared memory (apace-launch starts RouDi)\n"
    "  --schedule          apply the base config's schedule (SCHED_FIFO, CPU pinning); default off\n"
    "  --deterministic     replay: lock-step on a simulated clock (apace-replay --deterministic): apace-vio,\n"
    "                      apace-planner and apace-setpoint stepped in turn, as fast as they compute\n"
    "Exit 0 when the run completed (sim: goal reached) and nothing crashed, 1 when it failed, 2 for bad usage.\n";

int usage_error(const std::string& m) {
  std::cerr << "apace-hil: " << m << "\n";
  return 2;
}
bool number(const std::string& s, double* v) {
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end != s.c_str() && *end == '\0';
}
}  // namespace

int main(int argc, char** argv) {
  using namespace apace;
  const CliSpec spec{"apace-hil", kUsage,
                     {"--scenario", "--planner", "--vmax", "--out", "--timeout", "--seed", "--goal-tolerance", "--config",
                      "--domain", "--report", "--rate"},
                     {"--shm", "--schedule", "--as-fast-as-possible", "--deterministic", "--no-resume"}};
  int code = 0;
  const auto args = parse_cli(argc, argv, spec, &code);
  if (!args) return code;
  if (args->positional.empty()) return usage_error("expected a command: sim or replay (see --help)");
  const std::string cmd = args->positional[0];
  hil::HilCommonOptions common;
  std::error_code ec;
  common.bin_dir = std::filesystem::read_symlink("/proc/self/exe", ec).parent_path().string();
  if (ec) common.bin_dir = std::filesystem::path(argv[0]).parent_path().string();
  common.base_config = args->get("--config").value_or(std::string(APACE_SOURCE_DIR) + "/config/rt-hil.yaml");
  common.shm = args->has("--shm");
  common.keep_schedule = args->has("--schedule");
  double v = 0;
  if (const auto d = args->get("--domain")) {
    if (!number(*d, &v) || v < 0 || v > 230 || v != static_cast<int>(v)) return usage_error("--domain: integer in [0, 230]");
    common.domain = static_cast<int>(v);
  }
  const bool have_timeout = args->get("--timeout").has_value();
  if (const auto t = args->get("--timeout")) {
    if (!number(*t, &v) || !(v > 0) || v > 86400) return usage_error("--timeout: seconds in (0, 86400]");
    common.timeout_s = v;
  }
  if (cmd == "sim") {
    if (args->positional.size() != 1) return usage_error("sim takes no positional argument");
    for (const char* k : {"--report", "--rate"})
      if (args->get(k)) return usage_error(std::string(k) + " is for replay");
    if (args->has("--as-fast-as-possible") || args->has("--deterministic")) return usage_error("replay options given to sim");
    hil::HilSimOptions o;
    const auto scenario = args->get("--scenario");
    if (!scenario) return usage_error("sim: --scenario FILE is required");
    o.scenario = *scenario;
    o.planner = args->get("--planner").value_or("apace");
    if (o.planner != "apace" && o.planner != "paw" && o.planner != "pag")
      return usage_error("--planner: apace, paw or pag, got '" + o.planner + "'");
    if (const auto s = args->get("--vmax")) {
      if (!number(*s, &v) || !(v > 0) || v > 20) return usage_error("--vmax: a speed in (0, 20] m/s");
      o.vmax_mps = v;
    }
    if (const auto s = args->get("--seed")) {
      if (!number(*s, &v) || v < 0 || v > 9.0e15 || v != static_cast<double>(static_cast<long long>(v)))
        return usage_error("--seed: a non-negative integer");
      o.seed = static_cast<std::uint64_t>(v);
    }
    if (const auto s = args->get("--goal-tolerance")) {
      if (!number(*s, &v) || !(v > 0) || v > 10) return usage_error("--goal-tolerance: metres in (0, 10]");
      o.goal_tolerance_m = v;
    }
    o.resume_after_failsafe = !args->has("--no-resume");
    common.out_dir = args->get("--out").value_or("out/hil/" + std::filesystem::path(o.scenario).stem().string());
    o.common = common;
    return hil::run_hil_sim(o);
  }
  if (cmd == "replay") {
    if (args->positional.size() != 2) return usage_error("replay: expected one log FILE");
    if (args->has("--no-resume")) return usage_error("--no-resume is for sim");
    for (const char* k : {"--scenario", "--planner", "--vmax", "--seed", "--goal-tolerance", "--out"})
      if (args->get(k)) return usage_error(std::string(k) + " is for sim");
    hil::HilReplayOptions o;
    o.log_path = args->positional[1];
    const auto report = args->get("--report");
    if (!report) return usage_error("replay: --report DIR is required");
    common.out_dir = *report;
    if (!have_timeout) common.timeout_s = 0;  // from the log's length
    if (const auto r = args->get("--rate")) {
      if (args->has("--as-fast-as-possible")) return usage_error("--rate and --as-fast-as-possible exclude each other");
      if (!number(*r, &v) || !(v > 0) || v > 1000) return usage_error("--rate: a factor in (0, 1000]");
      o.rate = v;
    }
    o.as_fast_as_possible = args->has("--as-fast-as-possible");
    o.deterministic = args->has("--deterministic");
    if (o.deterministic && (args->get("--rate") || o.as_fast_as_possible))
      return usage_error("--deterministic excludes --rate and --as-fast-as-possible");
    o.common = common;
    return hil::run_hil_replay(o);
  }
  return usage_error("unknown command '" + cmd + "' (sim or replay)");
}

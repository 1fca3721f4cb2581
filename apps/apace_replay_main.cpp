// apace-replay: publishes a log's sensor topics on DDS with their recorded timing.
#include <cstdlib>
#include <iostream>
#include <sstream>

#include "apace/hil/replayer.hpp"
#include "apace/rt/messages.hpp"
#include "log_cli.hpp"

namespace {
constexpr const char* kUsage =
    "usage: apace-replay FILE --config FILE [--rate R | --as-fast-as-possible] [--loop] [--topics T1,T2|all]\n"
    "                    [--no-restamp] [--wait S] [--domain N] [--shm]\n"
    "       apace-replay FILE --config FILE --deterministic [--processes P1,P2] [--step-ms MS] [--tail S]\n"
    "                    [--step-timeout S] [--topics T1,T2] [--domain N]\n"
    "  --rate R                 replay speed factor (default 1.0: the recorded timing)\n"
    "  --as-fast-as-possible    no waiting between messages\n"
    "  --loop                   start over at the end, until SIGINT/SIGTERM\n"
    "  --topics LIST            topics to publish (default: camera frames and ground truth topics; 'all')\n"
    "  --no-restamp             keep the recorded Header_.stamp_ns (default: CLOCK_MONOTONIC at publication)\n"
    "  --wait S                 seconds to wait for readers before the first message (default 2)\n"
    "  --deterministic          lock-step replay on a simulated clock, as fast as the processes compute:\n"
    "                           steps the processes (clock.source: lockstep) one after the other on\n"
    "                           rt/apace/clock; same log + build = bit-identical outputs (hil/README.md);\n"
    "                           default topics: camera frames, goal, odometry (not with apace-vio)\n"
    "  --processes LIST         stepped processes in pipeline order (default apace-planner,apace-setpoint)\n"
    "  --step-ms MS             simulated time per step (default 10)\n"
    "  --tail S                 simulated seconds stepped after the last message (default 0.5)\n"
    "  --step-timeout S         no process answer this long: exit 1 (default 30)\n"
    "  A deterministic run prints one JSON line: steps, simulated_s, wall_s, real_time_factor, last_seq.\n"
    "Exit 0 after the whole file was published (or a stop signal), 1 on an error, 2 for bad usage.\n";
int usage_error(const std::string& m) {
  std::cerr << "apace-replay: " << m << "\n";
  return 2;
}
using apace::log_cli::parse_number;
}  // namespace

int main(int argc, char** argv) {
  using namespace apace;
  const CliSpec spec{"apace-replay", kUsage, {"--config", "--rate", "--topics", "--wait", "--domain", "--processes", "--step-ms", "--tail",
                      "--step-timeout"},
                     {"--as-fast-as-possible", "--loop", "--no-restamp", "--shm", "--deterministic"}};
  int code = 0;
  const auto args = parse_cli(argc, argv, spec, &code);
  if (!args) return code;
  if (args->positional.size() != 1) return usage_error("expected one FILE (see --help)");
  hil::ReplayOptions options;
  options.path = args->positional[0];
  rt::CommonOptions common;
  if (auto e = log_cli::parse_dds_options(*args, &common); !e.empty()) return usage_error(e);
  double v = 0;
  if (const auto r = args->get("--rate")) {
    if (args->has("--as-fast-as-possible")) return usage_error("--rate and --as-fast-as-possible exclude each other");
    if (!parse_number(*r, &v) || !(v > 0) || v > 1000) return usage_error("--rate: a factor in (0, 1000]");
    options.rate = v;
  }
  if (const auto w = args->get("--wait")) {
    if (!parse_number(*w, &v) || v < 0 || v > 3600) return usage_error("--wait: seconds in [0, 3600]");
    options.wait_for_readers_s = v;
  }
  options.as_fast_as_possible = args->has("--as-fast-as-possible");
  options.deterministic = args->has("--deterministic");
  if (options.deterministic) {
    if (args->has("--rate") || options.as_fast_as_possible || args->has("--loop") || args->has("--no-restamp"))
      return usage_error("--deterministic excludes --rate, --as-fast-as-possible, --loop and --no-restamp");
    if (const auto p = args->get("--processes")) {
      options.processes.clear();
      std::stringstream ss(*p);
      for (std::string part; std::getline(ss, part, ',');)
        if (!part.empty()) options.processes.push_back(part);
    }
    if (const auto ms = args->get("--step-ms")) {
      if (!parse_number(*ms, &v) || !(v >= 0.1) || v > 1000) return usage_error("--step-ms: milliseconds in [0.1, 1000]");
      options.step_s = v * 1e-3;
    }
    if (const auto t = args->get("--tail")) {
      if (!parse_number(*t, &v) || v < 0 || v > 3600) return usage_error("--tail: seconds in [0, 3600]");
      options.tail_s = v;
    }
    if (const auto t = args->get("--step-timeout")) {
      if (!parse_number(*t, &v) || !(v >= 0.1) || v > 3600) return usage_error("--step-timeout: seconds in [0.1, 3600]");
      options.step_timeout_s = v;
    }
  } else if (args->has("--processes") || args->has("--step-ms") || args->has("--tail") || args->has("--step-timeout")) {
    return usage_error("--processes, --step-ms, --tail and --step-timeout need --deterministic");
  }
  options.loop = args->has("--loop");
  options.restamp = !args->has("--no-restamp");
  if (auto e = log_cli::parse_topics(*args, &options.topics); !e.empty()) return usage_error(e);
  const auto& stop = rt::install_stop_signals();
  auto transport = log_cli::open_dds("apace-replay", common);
  if (!transport) return 1;
  auto replayer = hil::Replayer::create(transport->participant, options);
  if (!replayer) {
    std::cerr << "apace-replay: " << replayer.error().message << "\n";
    return 1;
  }
  rt::log_line("apace-replay", "info", "replaying " + log_cli::joined(replayer->topics()) + " from " + options.path);
  const auto st = replayer->run(stop);
  const auto& s = replayer->stats();
  if (!st) {
    std::cerr << "apace-replay: " << st.error().message << "\n";
    return 1;
  }
  if (options.deterministic) {
    namespace m = rt::msg;
    auto seq = [&](m::ClockTopic t) { return std::to_string(s.last_seq[static_cast<int>(t)]); };
    std::cout << "{\"steps\":" << s.steps << ",\"published\":" << s.published << ",\"simulated_s\":" << s.simulated_s
              << ",\"wall_s\":" << s.wall_s << ",\"real_time_factor\":" << (s.wall_s > 0 ? s.simulated_s / s.wall_s : 0.0)
              << ",\"last_seq\":{\"odometry\":" << seq(m::ClockTopic::kOdometry) << ",\"goal\":" << seq(m::ClockTopic::kGoal)
              << ",\"trajectory\":" << seq(m::ClockTopic::kTrajectory) << ",\"setpoint\":" << seq(m::ClockTopic::kSetpoint)
              << "}}\n" << std::flush;
    return 0;
  }
  rt::log_line("apace-replay", "info",
               "published " + std::to_string(s.published) + " messages, max lateness " +
                   std::to_string(s.max_lateness_s * 1e3) + " ms");
  return 0;
}

// apace-replay: publishes a log's sensor topics on DDS with their recorded timing.
#include <cstdlib>
#include <iostream>
#include <sstream>

#include "apace/app/cli.hpp"
#include "apace/hil/replayer.hpp"
#include "apace/rt/process_common.hpp"

namespace {
constexpr const char* kUsage =
    "usage: apace-replay FILE --config FILE [--rate R | --as-fast-as-possible] [--loop] [--topics T1,T2|all]\n"
    "                    [--no-restamp] [--wait S] [--domain N] [--shm]\n"
    "  --rate R                 replay speed factor (default 1.0: the recorded timing)\n"
    "  --as-fast-as-possible    no waiting between messages\n"
    "  --loop                   start over at the end, until SIGINT/SIGTERM\n"
    "  --topics LIST            topics to publish (default: camera frames and ground truth topics; 'all')\n"
    "  --no-restamp             keep the recorded Header_.stamp_ns (default: CLOCK_MONOTONIC at publication)\n"
    "  --wait S                 seconds to wait for readers before the first message (default 2)\n"
    "Exit 0 after the whole file was published (or a stop signal), 1 on an error, 2 for bad usage.\n";
int usage_error(const std::string& m) {
  std::cerr << "apace-replay: " << m << "\n";
  return 2;
}
bool parse_number(const std::string& s, double* v) {
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end != s.c_str() && *end == '\0';
}
}  // namespace

int main(int argc, char** argv) {
  using namespace apace;
  const CliSpec spec{"apace-replay", kUsage, {"--config", "--rate", "--topics", "--wait", "--domain"},
                     {"--as-fast-as-possible", "--loop", "--no-restamp", "--shm"}};
  int code = 0;
  const auto args = parse_cli(argc, argv, spec, &code);
  if (!args) return code;
  if (args->positional.size() != 1) return usage_error("expected one FILE (see --help)");
  hil::ReplayOptions options;
  options.path = args->positional[0];
  rt::CommonOptions common;
  const auto config = args->get("--config");
  if (!config) return usage_error("--config FILE is required (see --help)");
  common.config_path = *config;
  common.shm_override = args->has("--shm");
  double v = 0;
  if (const auto d = args->get("--domain")) {
    if (!parse_number(*d, &v) || v < 0 || v > 230 || v != static_cast<int>(v)) return usage_error("--domain: integer in [0, 230]");
    common.domain_override = static_cast<int>(v);
  }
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
  options.loop = args->has("--loop");
  options.restamp = !args->has("--no-restamp");
  if (const auto t = args->get("--topics")) {
    std::stringstream ss(*t);
    std::string part;
    while (std::getline(ss, part, ','))
      if (!part.empty()) options.topics.push_back(part);
    if (options.topics.empty()) return usage_error("--topics: empty list");
  }
  const auto& stop = rt::install_stop_signals();
  auto cfg = rt::load_with_overrides(common);
  if (!cfg) {
    std::cerr << "apace-replay: " << cfg.error().message << "\n";
    return 1;
  }
  auto transport = rt::open_transport("apace-replay", *cfg);
  if (!transport) {
    std::cerr << "apace-replay: " << transport.error().message << "\n";
    return 1;
  }
  auto replayer = hil::Replayer::create(transport->participant, options);
  if (!replayer) {
    std::cerr << "apace-replay: " << replayer.error().message << "\n";
    return 1;
  }
  std::string topics;
  for (const auto& t : replayer->topics()) topics += (topics.empty() ? "" : ",") + t;
  rt::log_line("apace-replay", "info", "replaying " + topics + " from " + options.path);
  const auto st = replayer->run(stop);
  const auto& s = replayer->stats();
  if (!st) {
    std::cerr << "apace-replay: " << st.error().message << "\n";
    return 1;
  }
  rt::log_line("apace-replay", "info",
               "published " + std::to_string(s.published) + " messages, max lateness " +
                   std::to_string(s.max_lateness_s * 1e3) + " ms");
  return 0;
}

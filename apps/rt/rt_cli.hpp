#pragma once
// Command line shared by the real-time process mains:
//   NAME --config FILE [--domain N] [--shm] [--duration S] [--log-dir DIR]
#include <cstdlib>
#include <iostream>
#include <optional>
#include <string>

#include "apace/app/cli.hpp"
#include "apace/rt/process_common.hpp"

namespace apace::app {

inline std::optional<rt::CommonOptions> parse_rt_cli(int argc, char** argv, const char* program,
                                                     const char* what, int* exit_code) {
  const std::string usage = std::string("usage: ") + program +
                            " --config FILE [--domain N] [--shm] [--duration S] [--log-dir DIR]\n  " + what +
                            "\n  --config FILE   process configuration (config/rt.yaml documents every key)\n"
                            "  --domain N      DDS domain id (overrides dds.domain_id)\n"
                            "  --shm           use iceoryx shared memory when RouDi runs (overrides dds.shared_memory)\n"
                            "  --duration S    stop after S seconds (default: until SIGINT/SIGTERM)\n"
                            "  --log-dir DIR   where the latency histograms go at shutdown (overrides log_dir)\n"
                            "Exit 0 after a clean stop, 1 on a runtime failure, 2 for bad usage or config.\n";
  const CliSpec spec{program, usage, {"--config", "--domain", "--duration", "--log-dir"}, {"--shm"}};
  auto args = parse_cli(argc, argv, spec, exit_code);
  if (!args) return std::nullopt;
  auto bad = [&](const std::string& m) {
    std::cerr << program << ": " << m << "\n";
    *exit_code = 2;
    return std::nullopt;
  };
  if (!args->positional.empty()) return bad("unexpected argument '" + args->positional.front() + "' (see --help)");
  rt::CommonOptions o;
  const auto config = args->get("--config");
  if (!config) return bad("--config FILE is required (see --help)");
  o.config_path = *config;
  if (const auto d = args->get("--domain")) {
    char* end = nullptr;
    const long v = std::strtol(d->c_str(), &end, 10);
    if (end == d->c_str() || *end != '\0' || v < 0 || v > 230) return bad("--domain: must be an integer in [0, 230]");
    o.domain_override = static_cast<int>(v);
  }
  if (const auto d = args->get("--duration")) {
    char* end = nullptr;
    const double v = std::strtod(d->c_str(), &end);
    if (end == d->c_str() || *end != '\0' || !(v > 0) || v > 1e6) return bad("--duration: must be a number of seconds > 0");
    o.duration_s = v;
  }
  o.shm_override = args->has("--shm");
  if (const auto l = args->get("--log-dir")) o.log_dir = *l;
  return o;
}

}  // namespace apace::app

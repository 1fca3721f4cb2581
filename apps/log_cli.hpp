#pragma once
// What apace-record and apace-replay parse and open the same way: the DDS options
// (--config FILE, --domain N, --shm), a comma-separated --topics list and the transport.
#include <cstdlib>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "apace/app/cli.hpp"
#include "apace/rt/process_common.hpp"

namespace apace::log_cli {

inline bool parse_number(const std::string& s, double* v) {
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end != s.c_str() && *end == '\0';
}

// Fills `common`; returns an error text ("" when fine).
inline std::string parse_dds_options(const CliArgs& args, rt::CommonOptions* common) {
  const auto config = args.get("--config");
  if (!config) return "--config FILE is required (see --help)";
  common->config_path = *config;
  common->shm_override = args.has("--shm");
  if (const auto d = args.get("--domain")) {
    double v = 0;
    if (!parse_number(*d, &v) || v < 0 || v > 230 || v != static_cast<int>(v)) return "--domain: integer in [0, 230]";
    common->domain_override = static_cast<int>(v);
  }
  return "";
}

// "--topics A,B": returns an error text ("" when fine, or when the option is absent).
inline std::string parse_topics(const CliArgs& args, std::vector<std::string>* out) {
  const auto t = args.get("--topics");
  if (!t) return "";
  std::stringstream ss(*t);
  for (std::string part; std::getline(ss, part, ',');)
    if (!part.empty()) out->push_back(part);
  return out->empty() ? "--topics: empty list" : "";
}

// Loads the configuration and opens the participant; prints the one-line error itself.
inline std::optional<rt::Transport> open_dds(const char* program, const rt::CommonOptions& common) {
  auto cfg = rt::load_with_overrides(common);
  if (!cfg) {
    std::cerr << program << ": " << cfg.error().message << "\n";
    return std::nullopt;
  }
  auto transport = rt::open_transport(program, *cfg);
  if (!transport) {
    std::cerr << program << ": " << transport.error().message << "\n";
    return std::nullopt;
  }
  return std::move(*transport);
}

inline std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& t : v) s += (s.empty() ? "" : ",") + t;
  return s;
}

}  // namespace apace::log_cli

// apace-log: inspects MCAP logs (info, cat, export-csv) and rebuilds cut-off ones (recover).
#include <cstdlib>
#include <fstream>
#include <iostream>

#include "apace/app/cli.hpp"
#include "apace/hil/log_tools.hpp"
#include "apace/hil/synthetic_log.hpp"

namespace {
constexpr const char* kUsage =
    "usage: apace-log info FILE\n"
    "       apace-log cat FILE [--topic T] [--limit N]\n"
    "       apace-log export-csv FILE [--topic T] [--out FILE.csv]\n"
    "       apace-log recover FILE --out FILE.mcap [--compression zstd|lz4|none]\n"
    "       apace-log synth OUT.mcap --scenario FILE [--duration S] [--rate HZ] [--speed MPS] [--compression C]\n"
    "  info        topics, schemas, message counts, rates and the time range\n"
    "  cat         one line per message, decoded (header and main fields)\n"
    "  export-csv  Odometry (default: every Odometry topic) or Setpoint (--topic) as CSV\n"
    "  recover     copies the complete chunks of a file cut off by a crash into a new file with summary\n"
    "  synth       writes a synthetic flight log: odometry (default 4 s at 50 Hz, moving along the start\n"
    "              heading at up to 0.5 m/s) and the scenario's goal, for deterministic replay tests\n"
    "Errors name the byte offset of the bad record. Exit 0 on success, 1 on a bad file, 2 for bad usage.\n";
int usage_error(const std::string& m) {
  std::cerr << "apace-log: " << m << "\n";
  return 2;
}
int fail(const std::string& m) {
  std::cerr << "apace-log: " << m << "\n";
  return 1;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace apace;
  const CliSpec spec{"apace-log", kUsage, {"--topic", "--limit", "--out", "--compression", "--scenario", "--duration", "--rate",
                                  "--speed"}, {}};
  int code = 0;
  const auto args = parse_cli(argc, argv, spec, &code);
  if (!args) return code;
  if (args->positional.size() != 2) return usage_error("expected a command and a FILE (see --help)");
  const std::string& cmd = args->positional[0];
  const std::string& file = args->positional[1];
  const std::string topic = args->get("--topic").value_or("");
  const auto only = [&](std::initializer_list<const char*> allowed) -> std::string {
    for (const auto& [k, v] : args->values) {
      (void)v;
      bool ok = false;
      for (const char* a : allowed) ok = ok || k == a;
      if (!ok) return k + " does not apply to " + cmd;
    }
    return "";
  };
  if (cmd == "info") {
    if (auto e = only({}); !e.empty()) return usage_error(e);
    auto st = hil::log_info(file, std::cout);
    return st ? 0 : fail(st.error().message);
  }
  if (cmd == "cat") {
    if (auto e = only({"--topic", "--limit"}); !e.empty()) return usage_error(e);
    std::uint64_t limit = 0;
    if (const auto l = args->get("--limit")) {
      char* end = nullptr;
      limit = std::strtoull(l->c_str(), &end, 10);
      if (end == l->c_str() || *end != '\0' || limit == 0) return usage_error("--limit: a positive integer");
    }
    auto st = hil::log_cat(file, topic, limit, std::cout);
    return st ? 0 : fail(st.error().message);
  }
  if (cmd == "export-csv") {
    if (auto e = only({"--topic", "--out"}); !e.empty()) return usage_error(e);
    Status st;
    if (const auto out = args->get("--out")) {
      std::ofstream f(*out);
      if (!f) return fail(*out + ": cannot create");
      st = hil::log_export_csv(file, topic, f);
      f.close();
      if (st && !f) return fail(*out + ": write failed");
    } else {
      st = hil::log_export_csv(file, topic, std::cout);
    }
    return st ? 0 : fail(st.error().message);
  }
  if (cmd == "recover") {
    if (auto e = only({"--out", "--compression"}); !e.empty()) return usage_error(e);
    const auto out = args->get("--out");
    if (!out) return usage_error("recover needs --out FILE.mcap (the input is never modified)");
    auto compression = hil::mcap::Compression::kZstd;
    if (const auto c = args->get("--compression")) {
      const auto k = hil::mcap::parse_compression(*c == "none" ? "" : *c);
      if (!k || c->empty()) return usage_error("--compression: zstd, lz4 or none, got '" + *c + "'");
      compression = *k;
    }
    auto r = hil::log_recover(file, *out, compression);
    if (!r) return fail(r.error().message);
    std::cout << "recovered " << r->messages << " messages from " << r->chunks << " complete chunks ("
              << r->valid_bytes << " of " << r->input_bytes << " bytes) into " << *out << "\n";
    if (r->input_was_complete) std::cout << "the input was already complete\n";
    if (!r->stopped_at.empty()) std::cout << "the valid part ends at: " << r->stopped_at << "\n";
    return 0;
  }
  if (cmd == "synth") {
    if (auto e = only({"--scenario", "--duration", "--rate", "--speed", "--compression"}); !e.empty()) return usage_error(e);
    hil::SyntheticLogOptions o;
    o.out_path = file;
    const auto scenario = args->get("--scenario");
    if (!scenario) return usage_error("synth needs --scenario FILE");
    o.scenario_path = *scenario;
    auto number = [&](const char* key, double* v) {
      const auto t = args->get(key);
      if (!t) return true;
      char* end = nullptr;
      *v = std::strtod(t->c_str(), &end);
      return end != t->c_str() && *end == '\0';
    };
    if (!number("--duration", &o.duration_s) || !number("--rate", &o.odometry_rate_hz) || !number("--speed", &o.speed_mps))
      return usage_error("--duration, --rate, --speed: numbers");
    if (const auto c = args->get("--compression")) {
      const auto k = hil::mcap::parse_compression(*c == "none" ? "" : *c);
      if (!k || c->empty()) return usage_error("--compression: zstd, lz4 or none, got '" + *c + "'");
      o.compression = *k;
    }
    auto r = hil::write_synthetic_log(o);
    if (!r) return fail(r.error().message);
    std::cout << "wrote " << r->messages << " messages to " << file << "\n";
    return 0;
  }
  return usage_error("unknown command '" + cmd + "' (info, cat, export-csv, recover, synth)");
}

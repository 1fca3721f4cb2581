// apace-record: records DDS topics into an MCAP log (CDR messages, ros2msg schemas, chunked,
// with summary). SIGINT/SIGTERM close the file properly; after a crash, apace-log recover.
#include <cstdlib>
#include <iostream>

#include "apace/hil/record_node.hpp"
#include "log_cli.hpp"

namespace {
constexpr const char* kUsage =
    "usage: apace-record --config FILE --out FILE.mcap [--topics T1,T2,...] [--compression zstd|lz4|none]\n"
    "                    [--chunk-kib N] [--domain N] [--shm] [--duration S]\n"
    "  --config FILE     process configuration (config/rt.yaml): DDS domain and transport\n"
    "  --out FILE        the MCAP file to write (replaced if it exists)\n"
    "  --topics LIST     comma-separated topics (default: every rt/apace topic)\n"
    "  --compression C   chunk compression (default zstd)\n"
    "  --chunk-kib N     uncompressed chunk size in KiB (default 4096)\n"
    "  --duration S      stop after S seconds (default: until SIGINT/SIGTERM)\n"
    "Exit 0 when the file was closed with its summary, 1 on a recording error, 2 for bad usage or config.\n";
int usage_error(const std::string& m) {
  std::cerr << "apace-record: " << m << "\n";
  return 2;
}
using apace::log_cli::parse_number;
}  // namespace

int main(int argc, char** argv) {
  using namespace apace;
  const CliSpec spec{"apace-record", kUsage,
                     {"--config", "--out", "--topics", "--compression", "--chunk-kib", "--domain", "--duration"},
                     {"--shm"}};
  int code = 0;
  const auto args = parse_cli(argc, argv, spec, &code);
  if (!args) return code;
  if (!args->positional.empty()) return usage_error("unexpected argument '" + args->positional.front() + "'");
  rt::CommonOptions common;
  if (auto e = log_cli::parse_dds_options(*args, &common); !e.empty()) return usage_error(e);
  double v = 0;
  double duration_s = 0;
  if (const auto d = args->get("--duration")) {
    if (!parse_number(*d, &v) || v <= 0 || v > 1e7) return usage_error("--duration: seconds > 0");
    duration_s = v;
  }
  hil::RecorderOptions options;
  const auto out = args->get("--out");
  if (!out) return usage_error("--out FILE is required (see --help)");
  options.out_path = *out;
  if (auto e = log_cli::parse_topics(*args, &options.topics); !e.empty()) return usage_error(e);
  if (const auto c = args->get("--compression")) {
    const auto k = hil::mcap::parse_compression(*c == "none" ? "" : *c);
    if (!k || c->empty()) return usage_error("--compression: zstd, lz4 or none, got '" + *c + "'");
    options.writer.compression = *k;
  }
  if (const auto c = args->get("--chunk-kib")) {
    if (!parse_number(*c, &v) || v < 1 || v > 262144 || v != static_cast<int>(v)) return usage_error("--chunk-kib: integer in [1, 262144]");
    options.writer.chunk_size = static_cast<std::size_t>(v) * 1024;
  }
  options.writer.library = std::string(apace_version()) + " apace-record";

  common.duration_s = duration_s;
  return hil::run_record(common, options);
}

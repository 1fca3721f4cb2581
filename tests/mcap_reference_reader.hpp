#pragma once
// Runs tests/mcap_js/read_mcap.mjs (@mcap/core + Foxglove's ros2msg/CDR decoders) on a file;
// its stdout (one fact per line) and stderr together, and its exit status.
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <string>

namespace apace::testing {

struct ReferenceRead {
  int exit_code = -1;
  std::string out;
};

inline bool reference_reader_installed() {
  return std::filesystem::exists(std::string(APACE_SOURCE_DIR) + "/tests/mcap_js/node_modules/@mcap/core");
}

inline ReferenceRead read_with_reference_reader(const std::string& file) {
  ReferenceRead r;
  const std::string cmd = "node " + std::string(APACE_SOURCE_DIR) + "/tests/mcap_js/read_mcap.mjs " + file + " 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) r.out.append(buf, n);
  const int status = ::pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace apace::testing

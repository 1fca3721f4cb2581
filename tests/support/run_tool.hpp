#pragma once
// Runs one of the project's command-line tools as a user would (through the cross build's
// emulator when there is one) and captures its exit status, stdout and stderr.
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

// Cross builds run tools through the same emulator as the test (cmake/ApaceTargets.cmake).
#ifndef APACE_TEST_LAUNCHER
#define APACE_TEST_LAUNCHER ""
#endif

namespace apace::testing {

struct ToolResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

// `tool` is a file name in <build>/bin; `args` is appended to the shell command as is.
inline ToolResult run_tool(const std::string& tool, const std::string& args) {
  namespace fs = std::filesystem;
  const fs::path tmp = fs::temp_directory_path() / ("apace_tool_" + std::to_string(::getpid()));
  fs::create_directories(tmp);
  const std::string err_file = (tmp / (tool + ".stderr")).string();
  const std::string cmd =
      std::string(APACE_TEST_LAUNCHER) + APACE_BINARY_DIR + "/bin/" + tool + " " + args + " 2>" + err_file;
  ToolResult r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  std::array<char, 4096> buf{};
  size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int status = ::pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream e(err_file);
  std::stringstream ss;
  ss << e.rdbuf();
  r.err = ss.str();
  return r;
}

}  // namespace apace::testing

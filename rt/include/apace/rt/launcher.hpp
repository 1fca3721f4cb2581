#pragma once
// apace-launch: starts RouDi (when shared memory is on and no RouDi of this user runs), then
// apace-vio, apace-planner and apace-setpoint (and first apace-sim when launch.sim); supervises them; forwards SIGINT/SIGTERM;
// stops everything it started by PID (processes first, RouDi last: RouDi SIGTERMs every
// process still registered with it when it stops); prints where the histograms went.
#include <string>
#include <vector>

#include "apace/rt/process_common.hpp"

namespace apace::rt {

struct LaunchOptions {
  CommonOptions common;        // --config, --domain, --shm, --duration, --log-dir
  std::string bin_dir;         // where the process executables are (apace-launch's folder)
  std::string roudi_binary = "/usr/bin/iox-roudi";
  double stop_timeout_s = 5.0; // SIGTERM, then SIGKILL after this
  // Command run in front of each process executable (not RouDi), e.g. `qemu-aarch64 -L
  // <sysroot>` when a cross build runs under emulation without binfmt_misc. From the
  // environment variable APACE_EXEC_PREFIX (split at whitespace); empty on a vehicle.
  std::vector<std::string> exec_prefix;
};

// Splits APACE_EXEC_PREFIX-style text at whitespace (no quoting: paths without spaces).
std::vector<std::string> split_exec_prefix(const char* text);

// Exit status: 0 after a clean stop (signal or --duration), 1 when a process failed or
// exited early, 2 for a bad configuration or a RouDi of another user.
int run_launcher(const LaunchOptions& options);

}  // namespace apace::rt

// apace-launch: starts RouDi (with --shm) and the real-time processes, supervises them and
// stops them by PID on SIGINT/SIGTERM or after --duration.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>

#include "apace/rt/launcher.hpp"
#include "rt_cli.hpp"

int main(int argc, char** argv) {
  int code = 0;
  const auto options = apace::app::parse_rt_cli(
      argc, argv, "apace-launch", "starts iox-roudi (--shm), apace-vio, apace-planner, apace-setpoint; supervises them",
      &code);
  if (!options) return code;
  apace::rt::LaunchOptions launch;
  launch.common = *options;
  std::error_code ec;
  launch.bin_dir = std::filesystem::read_symlink("/proc/self/exe", ec).parent_path().string();
  if (ec) launch.bin_dir = std::filesystem::path(argv[0]).parent_path().string();
  launch.exec_prefix = apace::rt::split_exec_prefix(std::getenv("APACE_EXEC_PREFIX"));
  return apace::rt::run_launcher(launch);
}

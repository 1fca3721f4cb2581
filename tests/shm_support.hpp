#pragma once
// Tests over iceoryx shared memory (label integration, RESOURCE_LOCK roudi): RouDi started and
// stopped by PID, and a node of the runner run in a child process under the allocation guard.
#include <sys/wait.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "apace/rt/node_runner.hpp"
#include "apace/rt/shm_probe.hpp"
#include "rt_process_harness.hpp"
#include "support/node_guard.hpp"

namespace apace::rt::testing {

// RouDi and its clients must be built for the same architecture: iceoryx keeps pthread
// mutexes and condition variables in its management segment, and their layout differs
// (pthread_mutex_t is 40 bytes on x86-64, 48 on aarch64; the segment is 65758056 bytes from
// the x86-64 RouDi, 65794920 from the aarch64 one). Aarch64 clients of the host's RouDi crash
// with SIGSEGV on the first access, so cross builds run the sysroot's RouDi under the emulator.
inline std::string roudi_path() {
  const bool emulated = std::string(APACE_TEST_EMULATOR).size() > 0;
  return emulated ? std::string(APACE_TEST_SYSROOT) + "/usr/bin/iox-roudi" : "/usr/bin/iox-roudi";
}

// Why RouDi cannot be started here ("" when it can).
inline std::string roudi_unavailable() {
  if (!std::filesystem::exists(roudi_path())) return roudi_path() + " not installed (scripts/install-deps)";
  if (probe_roudi().running) return "a RouDi already runs on this machine";
  return "";
}

// Starts RouDi and waits until it runs: its pid, or -1.
inline pid_t start_roudi(ProcessHarness& h) {
  const pid_t roudi = h.start_path(roudi_path(), "iox-roudi",
                                   {"-c", std::string(APACE_SOURCE_DIR) + "/config/roudi.toml", "-l", "warning"},
                                   /*target_binary=*/true);
  if (roudi <= 0) return -1;
  const std::uint64_t end = monotonic_ns() + 20'000'000'000ull;  // about 1 s emulated
  while (!probe_roudi().running && monotonic_ns() < end) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  return probe_roudi().running ? roudi : -1;
}

struct GuardedRun {
  std::uint64_t warmup_steps = 100;       // periods of start-up before the guard is armed
  std::uint64_t min_guarded_steps = 300;  // fewer guarded periods: exit 3
  bool eigen = false;                     // also Eigen's (process-wide) heap check
};

// Runs a node on run_node in a child of this process (fork: the interposed allocator and the
// guard come along) for duration_s over shared memory, the allocation guard armed around every
// period after the warm-up. Exit status: run_node's, or 3 when too few periods ran guarded; an
// allocation aborts the child with the allocating call's stack. Call before this process
// starts any thread (fork copies only the caller).
inline pid_t fork_guarded_node(const char* name, const std::function<std::unique_ptr<Node>()>& make_node,
                               const std::string& cfg, double duration_s, GuardedRun run) {
  const pid_t child = fork();
  if (child != 0) return child;
  CommonOptions options;
  options.config_path = cfg;
  options.shm_override = true;
  options.duration_s = duration_s;
  apace::testing::GuardedSteps guard(run.warmup_steps, run.eigen);
  const int code = run_node(name, options, make_node, &guard);
  std::fprintf(stderr, "%s node: %llu periods guarded\n", name, static_cast<unsigned long long>(guard.guarded_steps()));
  // exit, not _Exit: the iceoryx runtime deregisters from RouDi in its static destructors.
  std::exit(code != 0 ? code : guard.guarded_steps() >= run.min_guarded_steps ? 0 : 3);
}

// Waits up to timeout_s for a child: "exit N", "signal N", or "killed: timeout".
inline std::string wait_child(pid_t pid, double timeout_s) {
  int status = 0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  pid_t r = 0;
  while ((r = waitpid(pid, &status, WNOHANG)) == 0 && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  if (r == 0) {
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
    return "killed: timeout";
  }
  if (WIFSIGNALED(status)) return "signal " + std::to_string(WTERMSIG(status));
  return "exit " + std::to_string(WEXITSTATUS(status));
}

}  // namespace apace::rt::testing

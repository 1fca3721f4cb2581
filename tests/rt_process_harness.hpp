#pragma once
// Integration-test harness for rt/ processes: writes a process configuration into a fresh
// temporary folder, starts project executables with posix_spawn (stdout/stderr into a log
// file there), and stops every process it started by PID: SIGTERM, a bounded wait, then
// SIGKILL. Nothing here waits without a deadline.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace apace::rt::testing {

// Sanitizer builds start and run the processes several times slower (tests/README.md): the
// tests' waits on processes (and their ctest TIMEOUT) are multiplied by this one factor
// (cmake: APACE_SANITIZER_TIME_SCALE; 1 otherwise). The processes' own time limits in
// write_config() are not scaled: they are what the tests check, and a sanitizer build meets them.
#ifndef APACE_TEST_TIME_SCALE
#define APACE_TEST_TIME_SCALE 1
#endif
inline constexpr double kTimeScale = APACE_TEST_TIME_SCALE;
inline constexpr double scaled(double seconds) { return seconds * kTimeScale; }

class ProcessHarness {
 public:
  ProcessHarness() {
    dir_ = std::filesystem::temp_directory_path() / ("apace_rt_" + std::to_string(getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    // Cross builds: apace-launch starts its processes through the same emulator.
    std::string prefix = APACE_TEST_EMULATOR;
    std::erase(prefix, '\'');
    if (!prefix.empty()) setenv("APACE_EXEC_PREFIX", prefix.c_str(), 1);
  }
  ~ProcessHarness() {
    stop_all();
    if (!::testing::Test::HasFailure()) std::filesystem::remove_all(dir_);  // kept for a failed test
  }
  ProcessHarness(const ProcessHarness&) = delete;
  ProcessHarness& operator=(const ProcessHarness&) = delete;

  const std::filesystem::path& dir() const { return dir_; }

  // The process config for this test: loopback DDS, the paper room, PAG (fast on a shared CI
  // machine) with generous time budgets (like the planner tests: a Debug + sanitizer build
  // plans far slower than the 0.25 s deadline allows; the deadline itself is tested with the
  // planner), no schedule (no SCHED_FIFO on CI).
  std::string write_config(std::uint32_t domain, const std::string& extra_setpoint = "") const {
    const std::string src = APACE_SOURCE_DIR;
    const auto planner_path = dir_ / "planner.yaml";
    std::ofstream(planner_path) << "version: 1\ndeadline_s: 10.0\nfrontend: {max_time_s: 5.0}\n"
                                   "position: {max_time_s: 5.0}\npag_yaw: {max_time_s: 5.0}\n";
    const auto path = dir_ / "rt.yaml";
    std::ofstream f(path);
    f << "version: 1\n"
      << "scenario: " << src << "/scenarios/paper_room.yaml\n"
      << "log_dir: " << (dir_ / "histograms").string() << "\n"
      << "status_period_s: 0.2\n"
      << "dds:\n  domain_id: " << domain << "\n  udp_config: " << src << "/config/cyclonedds.xml\n"
      << "  shm_config: " << src << "/config/cyclonedds-shm.xml\n"
      << "planner:\n  method: pag\n  planner_config: " << planner_path.string()
      << "\n  replan_period_s: 0.3\n  expected_latency_s: 0.05\n"
      << "setpoint:\n  rate_hz: 100\n  max_trajectory_age_s: 1.0\n  max_odometry_age_s: 0.3\n  max_jump_m: 0.5\n"
      << extra_setpoint;
    return path.string();
  }

  // Starts build/bin/<program> with args; returns its PID (or -1).
  pid_t start(const std::string& program, const std::vector<std::string>& args) {
    const std::string exe = std::string(APACE_BINARY_DIR) + "/bin/" + program;
    return start_path(exe, program, args);
  }
  // `target_binary`: an executable of the target architecture outside the build (e.g. the
  // sysroot's iox-roudi), run through the emulator like the project's own.
  pid_t start_path(const std::string& exe, const std::string& log_name, const std::vector<std::string>& args,
                   bool target_binary = false) {
    const std::string log = (dir_ / (log_name + "." + std::to_string(++starts_) + ".log")).string();
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    std::vector<std::string> argv_s{exe};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    std::string path = exe;
    const std::string launcher = APACE_TEST_EMULATOR;
    const bool project_binary = target_binary || exe.rfind(APACE_BINARY_DIR, 0) == 0;  // not a host tool
    if (!launcher.empty() && project_binary) {
      // Cross builds: an aarch64 child cannot be exec'd without binfmt_misc, so it runs
      // through the emulator; `exec` keeps the PID (qemu-user delivers signals to its program).
      std::string cmd = "exec " + launcher;
      for (const auto& a : argv_s) cmd += "'" + a + "' ";
      argv_s = {"/bin/sh", "-c", cmd};
      path = "/bin/sh";
    }
    std::vector<char*> argv;
    for (auto& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t pid = -1;
    const int rc = posix_spawn(&pid, path.c_str(), &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) return -1;
    children_.push_back({pid, log, false, 0});
    logs_[pid] = log;
    return pid;
  }

  // SIGTERM (or `sig`), wait up to timeout_s, then SIGKILL. Returns the exit status
  // (-1 when killed or unknown). A child that already exited is only reaped, never signalled.
  int stop(pid_t pid, int sig = SIGTERM, double timeout_s = scaled(5.0)) {
    for (auto it = children_.begin(); it != children_.end(); ++it) {
      if (it->pid != pid) continue;
      int status = it->status;
      bool exited = it->exited;
      if (!exited) {
        ::kill(pid, sig);
        const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
        pid_t r = 0;
        while ((r = waitpid(pid, &status, WNOHANG)) == 0 && std::chrono::steady_clock::now() < end)
          std::this_thread::sleep_for(std::chrono::milliseconds(10));
        if (r == 0) {
          ::kill(pid, SIGKILL);
          waitpid(pid, &status, 0);
          status = -1;
        }
        exited = r > 0;
      }
      children_.erase(it);
      return (exited && status != -1 && WIFEXITED(status)) ? WEXITSTATUS(status) : -1;
    }
    return -1;
  }
  void stop_all() {
    while (!children_.empty()) stop(children_.back().pid);
  }
  // Reaps the child if it has exited (its status is kept for stop()).
  bool running(pid_t pid) {
    for (auto& c : children_) {
      if (c.pid != pid) continue;
      if (c.exited) return false;
      if (waitpid(pid, &c.status, WNOHANG) == pid) c.exited = true;
      return !c.exited;
    }
    return false;
  }

  // Also after stop(): a stopped process's stop line is in its log.
  std::string log_of(pid_t pid) const {
    const auto it = logs_.find(pid);
    return it == logs_.end() ? "" : read(it->second);
  }
  // Waits up to timeout_s for `text` in the process's log; false when it exited first.
  bool wait_for_log(pid_t pid, const std::string& text, double timeout_s) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < end) {
      if (log_of(pid).find(text) != std::string::npos) return true;
      if (!running(pid)) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }
  // Every log written so far (for failure messages).
  std::string all_logs() const {
    std::string out;
    for (const auto& entry : std::filesystem::directory_iterator(dir_))
      if (entry.path().extension() == ".log") out += "--- " + entry.path().filename().string() + "\n" + read(entry.path());
    return out;
  }
  static std::string read(const std::filesystem::path& p) {
    std::ifstream f(p);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
  }

 private:
  struct Child {
    pid_t pid;
    std::string log;
    bool exited = false;
    int status = 0;
  };
  std::filesystem::path dir_;
  std::vector<Child> children_;
  std::map<pid_t, std::string> logs_;
  int starts_ = 0;
};

}  // namespace apace::rt::testing

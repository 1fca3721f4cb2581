#include "apace/rt/launcher.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <thread>
#include <vector>

#include "apace/rt/shm_probe.hpp"

extern char** environ;

namespace apace::rt {

namespace {
constexpr std::string_view kName = "apace-launch";

struct Child {
  std::string name;
  pid_t pid = -1;
  bool exited = false;
  int status = 0;
};

// `prefix` (e.g. an emulator command) runs in front of exe when it is not empty.
pid_t spawn(const std::vector<std::string>& prefix, const std::string& exe, const std::vector<std::string>& args) {
  std::vector<std::string> argv_s = prefix;
  argv_s.push_back(exe);
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  if (posix_spawnp(&pid, argv_s[0].c_str(), nullptr, nullptr, argv.data(), environ) != 0) return -1;
  return pid;
}

// Reaps child if it exited; true while it runs.
bool alive(Child& c) {
  if (c.exited) return false;
  const pid_t r = waitpid(c.pid, &c.status, WNOHANG);
  if (r == c.pid) c.exited = true;
  return !c.exited;
}

// SIGTERM, wait, SIGKILL: by PID, only processes this launcher started.
void stop(Child& c, double timeout_s) {
  if (!alive(c)) return;
  ::kill(c.pid, SIGTERM);
  const std::uint64_t end = monotonic_ns() + static_cast<std::uint64_t>(timeout_s * 1e9);
  while (alive(c) && monotonic_ns() < end) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (alive(c)) {
    log_line(kName, "warn", c.name + " (pid " + std::to_string(c.pid) + ") ignored SIGTERM: SIGKILL");
    ::kill(c.pid, SIGKILL);
    waitpid(c.pid, &c.status, 0);
    c.exited = true;
    c.status = -1;
  }
}

bool clean_exit(const Child& c) { return c.exited && c.status != -1 && WIFEXITED(c.status) && WEXITSTATUS(c.status) == 0; }
}  // namespace

std::vector<std::string> split_exec_prefix(const char* text) {
  std::vector<std::string> out;
  if (text == nullptr) return out;
  std::string word;
  for (const char* c = text;; ++c) {
    if (*c == '\0' || *c == ' ' || *c == '\t' || *c == '\n') {
      if (!word.empty()) out.push_back(word);
      word.clear();
      if (*c == '\0') break;
    } else {
      word += *c;
    }
  }
  return out;
}

namespace {
// What apace-launch started, and the order it stops it in: processes (reverse start order), the
// CAN bus, RouDi last.
class Launch {
 public:
  Launch(const LaunchOptions& options, const ProcessConfig& cfg) : options_(options), cfg_(cfg) {}

  // 0, or the exit status of a failed start (what was started is stopped again).
  int start_roudi() {
    if (!cfg_.dds.shared_memory) return 0;
    RoudiProbe probe = probe_roudi();
    if (probe.running && !probe.same_user) {
      log_line(kName, "error", "shared memory: " + probe.detail + "; RouDi and the processes must run as one user");
      return 2;
    }
    if (probe.running) {
      log_line(kName, "info", "shared memory: using the RouDi already running (this user's); it is not stopped here");
      return 0;
    }
    if (!std::filesystem::exists(options_.roudi_binary)) {
      log_line(kName, "error", options_.roudi_binary + " not found (scripts/install-deps installs iceoryx)");
      return 2;
    }
    roudi_.pid = spawn({}, options_.roudi_binary, {"-c", cfg_.dds.roudi_config, "-l", "warning"});
    if (roudi_.pid <= 0) {
      log_line(kName, "error", "cannot start " + options_.roudi_binary);
      return 1;
    }
    started_roudi_ = true;
    log_line(kName, "info", "started iox-roudi pid " + std::to_string(roudi_.pid) + " -c " + cfg_.dds.roudi_config);
    const std::uint64_t end = monotonic_ns() + 5'000'000'000ull;
    while (!(probe = probe_roudi()).running && alive(roudi_) && monotonic_ns() < end)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (probe.running && probe.same_user) return 0;
    log_line(kName, "error", "RouDi did not come up for this user: " + probe.detail);
    stop_services();
    return 1;
  }

  // launch.cyphal_bus: the Unix virtual CAN bus (apace-can bus) the autopilot link runs over;
  // up before any process opens it, stopped after them.
  int start_bus() {
    if (cfg_.launch.cyphal_bus.empty()) return 0;
    const std::string path = cfg_.launch.cyphal_bus.substr(5);
    std::error_code ec;
    std::filesystem::remove(path, ec);  // a stale socket would look ready
    bus_.pid = spawn(options_.exec_prefix, (std::filesystem::path(options_.bin_dir) / "apace-can").string(),
                     {"bus", cfg_.launch.cyphal_bus});
    if (bus_.pid <= 0) {
      log_line(kName, "error", "cannot start apace-can from " + options_.bin_dir);
      stop_services();
      return 1;
    }
    const std::uint64_t end = monotonic_ns() + 5'000'000'000ull;
    while (!std::filesystem::exists(path, ec) && alive(bus_) && monotonic_ns() < end)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (!std::filesystem::exists(path, ec)) {
      log_line(kName, "error", "apace-can bus did not come up on " + cfg_.launch.cyphal_bus);
      stop_services();
      return 1;
    }
    log_line(kName, "info", "started apace-can bus pid " + std::to_string(bus_.pid) + " on " + cfg_.launch.cyphal_bus);
    return 0;
  }

  // 0, or 1 when one could not be started (those before it run and are stopped later).
  int start_processes() {
    std::vector<std::string> args{"--config", options_.common.config_path, "--domain",
                                  std::to_string(cfg_.dds.domain_id), "--log-dir", cfg_.log_dir};
    if (cfg_.dds.shared_memory) args.push_back("--shm");
    if (!options_.exec_prefix.empty()) log_line(kName, "info", "processes start through " + options_.exec_prefix.front());
    std::vector<std::string> names{"apace-vio", "apace-planner", "apace-setpoint"};
    if (cfg_.launch.sim) names.insert(names.begin(), "apace-sim");  // the world first: its frames feed apace-vio
    for (const std::string& name : names) {
      Child c{name};
      c.pid = spawn(options_.exec_prefix, (std::filesystem::path(options_.bin_dir) / name).string(), args);
      if (c.pid <= 0) {
        log_line(kName, "error", "cannot start " + name + " from " + options_.bin_dir);
        return 1;
      }
      log_line(kName, "info", "started " + name + " pid " + std::to_string(c.pid));
      children_.push_back(c);
    }
    return 0;
  }

  // Until a signal, --duration, a failure (1) or, in lock-step, every process's clean end.
  int supervise(const std::atomic<bool>& stop_flag) {
    const std::uint64_t end_ns = stop_time_ns(options_.common.duration_s);
    // Lock-step: the conductor's end command ends every process with status 0; that is the
    // end of the run, not a failure.
    const bool lockstep = cfg_.clock.source == "lockstep";
    int rc = 0;
    while (rc == 0 && !stop_flag.load()) {
      if (end_ns != 0 && monotonic_ns() >= end_ns) break;
      bool all_ended_cleanly = !children_.empty();
      for (auto& c : children_) {
        const bool running = alive(c);
        all_ended_cleanly = all_ended_cleanly && !running && clean_exit(c);
        if (!running && !(lockstep && clean_exit(c))) {
          log_line(kName, "error", c.name + " (pid " + std::to_string(c.pid) + ") exited early (" + how(c) +
                                       "): stopping everything");
          rc = 1;
        }
      }
      if (lockstep && all_ended_cleanly) {
        log_line(kName, "info", "lock-step run ended: every process exited with status 0");
        break;
      }
      if (!services_alive()) rc = 1;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (stop_flag.load()) log_line(kName, "info", "signal received: stopping");
    return rc;
  }

  // Everything, in order; rc becomes 1 when a process did not stop cleanly.
  int stop_all(int rc) {
    for (auto it = children_.rbegin(); it != children_.rend(); ++it) {
      const bool was_running = !it->exited;
      stop(*it, options_.stop_timeout_s);
      if (was_running && !clean_exit(*it)) {
        log_line(kName, "warn", it->name + " did not stop cleanly");
        rc = rc == 0 ? 1 : rc;
      }
    }
    stop_services(true);
    return rc;
  }

  void report_histograms() const {
    std::vector<std::string> histograms{"apace-vio-loop", "apace-planner-plan", "apace-setpoint-loop"};
    if (cfg_.launch.sim) histograms.push_back("apace-sim-loop");
    for (const std::string& f : histograms) {
      const auto path = std::filesystem::path(cfg_.log_dir) / (f + "-histograms.json");
      log_line(kName, "info", f + " histograms: " +
                                  (std::filesystem::exists(path) ? path.string() : path.string() + " (missing)"));
    }
  }

 private:
  static std::string how(const Child& c) {
    return WIFEXITED(c.status) ? "status " + std::to_string(WEXITSTATUS(c.status))
                               : "signal " + std::to_string(WTERMSIG(c.status));
  }
  bool services_alive() {
    bool ok = true;
    if (bus_.pid > 0 && !alive(bus_)) {
      log_line(kName, "error", "apace-can bus exited: stopping everything");
      ok = false;
    }
    if (started_roudi_ && !alive(roudi_)) {
      log_line(kName, "error", "iox-roudi exited: stopping everything");
      ok = false;
    }
    return ok;
  }
  // The bus, then RouDi (logged when the run had started them).
  void stop_services(bool log = false) {
    if (bus_.pid > 0) {
      stop(bus_, options_.stop_timeout_s);
      if (log) log_line(kName, "info", "stopped apace-can bus pid " + std::to_string(bus_.pid));
      bus_.pid = 0;
    }
    if (started_roudi_) {
      stop(roudi_, options_.stop_timeout_s);
      if (log) log_line(kName, "info", "stopped iox-roudi pid " + std::to_string(roudi_.pid));
      started_roudi_ = false;
    }
  }

  const LaunchOptions& options_;
  const ProcessConfig& cfg_;
  std::vector<Child> children_;
  Child roudi_{"iox-roudi"}, bus_{"apace-can bus"};
  bool started_roudi_ = false;
};
}  // namespace

int run_launcher(const LaunchOptions& options) {
  auto cfg = load_with_overrides(options.common);
  if (log_failure(kName, cfg)) return 2;
  const auto& stop_flag = install_stop_signals();
  Launch launch(options, *cfg);
  if (const int rc = launch.start_roudi(); rc != 0) return rc;
  if (const int rc = launch.start_bus(); rc != 0) return rc;
  int rc = launch.start_processes();
  if (rc == 0) rc = launch.supervise(stop_flag);
  rc = launch.stop_all(rc);
  launch.report_histograms();
  return rc;
}

}  // namespace apace::rt

// apace-hil sim / replay (hil_run.hpp): run config, processes, stop by PID, report.
#include "apace/hil/hil_run.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <optional>
#include <regex>
#include <sstream>
#include <thread>
#include <vector>

#include "apace/hil/hil_report.hpp"
#include "apace/hil/mcap_reader.hpp"
#include "apace/planner/planner_config.hpp"
#include "apace/rt/dds.hpp"
#include "apace/guidance/flight_state.hpp"
#include "apace/rt/launcher.hpp"
#include "apace/rt/messages.hpp"
#include "apace/rt/process_common.hpp"
#include "apace/rt/process_config.hpp"
#include "apace/scenario/scenario.hpp"

extern char** environ;

namespace apace::hil {
namespace {
namespace fs = std::filesystem;
using rt::monotonic_ns;

void say(const std::string& s) { std::cerr << "apace-hil: " << s << "\n" << std::flush; }

// A child process (a project executable) with its output in a log file; stopped by PID only.
// Started through APACE_EXEC_PREFIX when set, as apace-launch starts its processes (the
// emulator of a cross build without binfmt_misc; empty on a vehicle).
class Proc {
 public:
  Proc(std::string name, const std::string& exe, const std::vector<std::string>& args, const std::string& log)
      : name_(std::move(name)), log_(log) {
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    std::vector<std::string> argv_s = rt::split_exec_prefix(std::getenv("APACE_EXEC_PREFIX"));
    argv_s.push_back(exe);
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (posix_spawnp(&pid_, argv_s[0].c_str(), &fa, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&fa);
  }
  Proc(const Proc&) = delete;
  Proc& operator=(const Proc&) = delete;
  ~Proc() { stop(SIGKILL, 0.0); }
  bool started() const { return pid_ > 0; }
  bool alive() {
    if (pid_ <= 0 || exited_) return false;
    if (waitpid(pid_, &status_, WNOHANG) == pid_) exited_ = true;
    return !exited_;
  }
  // `sig`, then SIGKILL after grace_s. True when it exited by itself with status 0.
  bool stop(int sig, double grace_s) {
    if (alive()) {
      ::kill(pid_, sig);
      const std::uint64_t end = monotonic_ns() + static_cast<std::uint64_t>(grace_s * 1e9);
      while (alive() && monotonic_ns() < end) std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (alive()) {
        if (sig != SIGKILL) say(name_ + " (pid " + std::to_string(pid_) + ") did not stop on signal " +
                                std::to_string(sig) + ": SIGKILL");
        ::kill(pid_, SIGKILL);
        waitpid(pid_, &status_, 0);
        exited_ = true;
        killed_ = true;
      }
    }
    return clean();
  }
  bool clean() const { return exited_ && !killed_ && WIFEXITED(status_) && WEXITSTATUS(status_) == 0; }
  std::string how() const {
    if (!exited_) return "running";
    if (killed_) return "killed";
    if (WIFEXITED(status_)) return "exit status " + std::to_string(WEXITSTATUS(status_));
    return "signal " + std::to_string(WTERMSIG(status_));
  }
  std::string log_text() const {
    std::ifstream f(log_);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
  }
  bool log_has(const std::string& what) const { return log_text().find(what) != std::string::npos; }
  const std::string& name() const { return name_; }
  const std::string& log() const { return log_; }
  pid_t pid() const { return pid_; }

 private:
  std::string name_, log_;
  pid_t pid_ = -1;
  int status_ = 0;
  bool exited_ = false, killed_ = false;
};

// SIGINT / SIGTERM to apace-hil: every wait ends, the run stops its processes and reports.
const std::atomic<bool>* g_stop = nullptr;
bool interrupted() { return g_stop && g_stop->load(); }

bool wait_until(const std::function<bool()>& done, double timeout_s, const std::function<bool()>& abort = {}) {
  const std::uint64_t end = monotonic_ns() + static_cast<std::uint64_t>(timeout_s * 1e9);
  while (monotonic_ns() < end) {
    if (done()) return true;
    if ((abort && abort()) || interrupted()) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return done();
}

std::string n(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}
std::string b(bool v) { return v ? "true" : "false"; }

Status write_text(const fs::path& p, const std::string& text) {
  std::ofstream f(p);
  f << text;
  if (!f) return make_error(ErrorCode::kIoError, "cannot write " + p.string());
  return {};
}

std::string read_text(const std::string& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// The scenario with limits.v_max_mps replaced (the planner's top speed comes from the scenario).
Result<std::string> scenario_with_vmax(const std::string& path, double vmax) {
  const std::string text = read_text(path);
  const std::regex re("(v_max_mps:\\s*)([-+0-9.eE]+)");
  const auto count = std::distance(std::sregex_iterator(text.begin(), text.end(), re), std::sregex_iterator());
  if (count != 1)
    return make_error(ErrorCode::kInvalidArgument, path + ": --vmax needs exactly one 'v_max_mps: NUMBER' in the scenario");
  std::smatch m;
  std::regex_search(text, m, re);
  const auto at = static_cast<std::size_t>(m.position(2));
  return text.substr(0, at) + n(vmax) + text.substr(at + static_cast<std::size_t>(m.length(2)));
}

// The common part of both runs: the run config on disk and the report options it implies.
struct Prepared {
  rt::ProcessConfig cfg;
  std::string config_path;
  double deadline_s = 0.25;
};

Result<Prepared> prepare(const HilCommonOptions& o, const std::function<void(rt::ProcessConfig&)>& edit) {
  auto base = rt::load_process_config(o.base_config);
  if (!base) return Unexpected<Error>{base.error()};
  Prepared p;
  p.cfg = *base;
  const fs::path dir = fs::absolute(o.out_dir);
  std::error_code ec;
  fs::create_directories(dir / "logs", ec);
  if (ec) return make_error(ErrorCode::kIoError, "cannot create " + (dir / "logs").string() + ": " + ec.message());
  p.cfg.log_dir = (dir / "logs").string();
  p.cfg.dds.domain_id = static_cast<std::uint32_t>(o.domain >= 0 ? o.domain : 1 + getpid() % 200);
  if (o.shm) p.cfg.dds.shared_memory = true;
  if (!o.keep_schedule) p.cfg.schedule.clear();
  edit(p.cfg);
  if (!p.cfg.planner.planner_config.empty()) {
    auto pc = load_planner_config(p.cfg.planner.planner_config);
    if (!pc) return Unexpected<Error>{pc.error()};
    p.deadline_s = pc->deadline_s;
  }
  p.config_path = (dir / "run.yaml").string();
  const std::string yaml = "# Written by apace-hil: the run's complete process configuration (keys: config/rt.yaml).\n" +
                           rt::format_process_config_yaml(p.cfg);
  if (auto s = write_text(p.config_path, yaml); !s) return Unexpected<Error>{s.error()};
  // Read back: the written file must be a valid config (the processes read it).
  if (auto check = rt::load_process_config(p.config_path); !check) return Unexpected<Error>{check.error()};
  return p;
}

std::string exe(const HilCommonOptions& o, const std::string& name) { return (fs::path(o.bin_dir) / name).string(); }

// Observes the true vehicle (rt/apace/sim/ground_truth) and the estimate on its own participant.
class Watcher {
 public:
  static Result<std::unique_ptr<Watcher>> create(const rt::ProcessConfig& c) {
    auto w = std::make_unique<Watcher>();
    auto p = rt::Participant::create({c.dds.domain_id, c.dds.udp_config});
    if (!p) return Unexpected<Error>{p.error()};
    w->pp_ = std::move(*p);
    auto gt = rt::Topic<rt::msg::Odometry>::create(w->pp_, rt::kGroundTruthTopic);
    auto od = rt::Topic<rt::msg::Odometry>::create(w->pp_);
    auto fs = rt::Topic<rt::msg::FlightState>::create(w->pp_);
    if (!gt || !od || !fs) return make_error(ErrorCode::kIoError, "cannot create the observer's topics");
    w->gt_topic_ = std::move(*gt), w->od_topic_ = std::move(*od), w->fs_topic_ = std::move(*fs);
    auto gr = rt::Reader<rt::msg::Odometry>::create(w->pp_, w->gt_topic_);
    auto orr = rt::Reader<rt::msg::Odometry>::create(w->pp_, w->od_topic_);
    auto fr = rt::Reader<rt::msg::FlightState>::create(w->pp_, w->fs_topic_);
    if (!gr || !orr || !fr) return make_error(ErrorCode::kIoError, "cannot create the observer's readers");
    w->gt_ = std::move(*gr), w->od_ = std::move(*orr), w->fs_ = std::move(*fr);
    return w;
  }
  void poll() {
    if (auto r = rt::take_latest_valid(gt_, truth_, rx_); r && *r) have_truth_ = true;
    if (auto r = rt::take_latest_valid(od_, odom_, rx_); r && *r) {
      have_odom_ = true;
      const bool tracking = odom_.estimator_state == static_cast<std::uint8_t>(rt::msg::EstimatorState::kTracking);
      if (!tracking) tracking_since_ns_ = 0;
      else if (tracking_since_ns_ == 0) tracking_since_ns_ = monotonic_ns();
      odom_rx_ns_ = monotonic_ns();
    }
    if (auto r = rt::take_latest_valid(fs_, flight_, rx_); r && *r) have_flight_ = true;
  }
  // In a failsafe hold (estimator lost, planner failure) that waits for a new goal command.
  bool failsafe_hold() const {
    return have_flight_ && flight_.state == static_cast<std::uint8_t>(guidance::FlightState::kHold) &&
           (flight_.reason == static_cast<std::uint8_t>(guidance::TransitionReason::kEstimatorLost) ||
            flight_.reason == static_cast<std::uint8_t>(guidance::TransitionReason::kPlannerFailure));
  }
  // The estimator has tracked, with fresh estimates, for at least s seconds.
  bool tracking_for(double s) const {
    const std::uint64_t now = monotonic_ns();
    return tracking_since_ns_ != 0 && now - odom_rx_ns_ < 300'000'000ull &&
           now - tracking_since_ns_ >= static_cast<std::uint64_t>(s * 1e9);
  }
  bool have_truth() const { return have_truth_; }
  bool have_odometry() const { return have_odom_; }
  const rt::msg::Odometry& truth() const { return truth_; }

 private:
  rt::Participant pp_;
  rt::Topic<rt::msg::Odometry> gt_topic_, od_topic_;
  rt::Topic<rt::msg::FlightState> fs_topic_;
  rt::Reader<rt::msg::Odometry> gt_, od_;
  rt::Reader<rt::msg::FlightState> fs_;
  rt::msg::Odometry truth_{}, odom_{};
  rt::msg::FlightState flight_{};
  rt::ReceiveCounters rx_;
  std::uint64_t tracking_since_ns_ = 0, odom_rx_ns_ = 0;
  bool have_truth_ = false, have_odom_ = false, have_flight_ = false;
};

// Writes the report of `mcap`, prints the summary; false when the log cannot be read.
bool report(const std::string& mcap, const std::string& dir, const HilReportOptions& ro, const std::string& run_json,
            const std::string& title, HilReport* out) {
  auto log = read_hil_log(mcap);
  if (!log) {
    say("report: " + log.error().message);
    return false;
  }
  *out = analyze_hil_log(*log, ro);
  if (auto s = write_hil_report(*out, dir, run_json, title); !s) {
    say("report: " + s.error().message);
    return false;
  }
  std::cout << hil_report_text(*out) << std::flush;
  return true;
}

std::string jq(const std::string& s) { return "\"" + s + "\""; }

// apace-record is up before the flight software starts (false: it is not, and why was said).
bool recording(Proc& recorder) {
  if (recorder.started() &&
      wait_until([&] { return recorder.log_has("recording "); }, 15.0, [&] { return !recorder.alive(); }))
    return true;
  say("apace-record did not start (" + recorder.how() + "): " + recorder.log());
  return false;
}

// Both runs' processes: apace-record into `mcap`, then, once it records, apace-launch, from the
// run config on the run's DDS domain; their output in the run's log folder.
struct RunProcesses {
  std::vector<std::string> common;  // --config RUN.yaml --domain N: what every process is given
  std::unique_ptr<Proc> recorder, launch;
  std::string failure;  // apace-launch could not be started ("" when it was)
};

// nullopt when apace-record did not start (said why; it is killed when the result goes).
std::optional<RunProcesses> start_recorder_and_launch(const HilCommonOptions& o, const Prepared& prep,
                                                      const std::string& mcap) {
  RunProcesses r;
  const std::string& logs = prep.cfg.log_dir;
  r.common = {"--config", prep.config_path, "--domain", std::to_string(prep.cfg.dds.domain_id)};
  std::vector<std::string> rec_args = r.common;
  rec_args.insert(rec_args.end(), {"--out", mcap});
  r.recorder = std::make_unique<Proc>("apace-record", exe(o, "apace-record"), rec_args, logs + "/apace-record.log");
  if (!recording(*r.recorder)) return std::nullopt;
  std::vector<std::string> launch_args = r.common;
  if (o.shm) launch_args.push_back("--shm");
  r.launch = std::make_unique<Proc>("apace-launch", exe(o, "apace-launch"), launch_args, logs + "/apace-launch.log");
  if (!r.launch->started()) r.failure = "cannot start apace-launch from " + o.bin_dir;
  return r;
}

// Stops the flight processes (apace-launch forwards the signal and stops its children by PID),
// then the recorder, so the log holds the whole run. Returns a failure text ("" when clean).
std::string stop_all(Proc& launch, Proc* recorder) {
  std::string why;
  const bool launch_was_running = launch.alive();
  if (!launch.stop(SIGINT, 40.0) && launch_was_running) why = "apace-launch did not stop cleanly (" + launch.how() + ")";
  if (recorder && !recorder->stop(SIGINT, 15.0)) {
    if (why.empty()) why = "apace-record did not stop cleanly (" + recorder->how() + ")";
  }
  return why;
}

}  // namespace

int run_hil_sim(const HilSimOptions& o) {
  g_stop = &rt::install_stop_signals();
  auto scenario = load_scenario(o.scenario);
  if (!scenario) {
    say(scenario.error().message);
    return 2;
  }
  const fs::path dir = fs::absolute(o.common.out_dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  const double vmax = o.vmax_mps > 0 ? o.vmax_mps : scenario->v_max_mps;
  auto scen_text = scenario_with_vmax(o.scenario, vmax);
  if (!scen_text) {
    say(scen_text.error().message);
    return 2;
  }
  const fs::path scen_path = dir / "scenario.yaml";
  if (auto s = write_text(scen_path, *scen_text); !s) {
    say(s.error().message);
    return 2;
  }
  if (auto check = load_scenario(scen_path.string()); !check || std::abs(check->v_max_mps - vmax) > 1e-12) {
    say(scen_path.string() + ": the scenario with --vmax does not load back" + (check ? "" : ": " + check.error().message));
    return 2;
  }
  // The bus socket path must fit sockaddr_un (108 bytes).
  std::string bus = "unix:" + (dir / "can.sock").string();
  if (bus.size() - 5 >= 100) bus = "unix:/tmp/apace-hil-" + std::to_string(getpid()) + ".sock";
  auto prep = prepare(o.common, [&](rt::ProcessConfig& c) {
    c.scenario = scen_path.string();
    c.planner.method = o.planner;
    c.sim.seed = o.seed;
    c.launch.sim = true;
    c.launch.cyphal_bus = bus;
    c.sim.setpoint_input = "cyphal";
    c.setpoint.link.kind = "cyphal";
    c.setpoint.link.cyphal.interface = bus;
    c.flight.autopilot_link = "none";  // Cyphal heartbeats carry no arming / offboard state
    if (c.vio.source != "camera_topic") c.vio.source = "camera_topic";
  });
  if (!prep) {
    say(prep.error().message);
    return 2;
  }
  const rt::ProcessConfig& cfg = prep->cfg;
  const std::string mcap = (dir / "run.mcap").string();
  const Eigen::Vector3d goal = scenario->goal_position_m;
  say("closed-loop HIL: " + o.planner + " at " + n(vmax) + " m/s on " + scenario->name + ", DDS domain " +
      std::to_string(cfg.dds.domain_id) + ", Cyphal bus " + bus + "; run folder " + dir.string());

  auto watcher = Watcher::create(cfg);
  if (!watcher) {
    say("observer: " + watcher.error().message);
    return 1;
  }
  const std::string logs = cfg.log_dir;
  auto procs = start_recorder_and_launch(o.common, *prep, mcap);
  if (!procs) return 1;
  const std::vector<std::string>& common = procs->common;
  Proc &recorder = *procs->recorder, &launch = *procs->launch;
  std::string failure = procs->failure;
  const auto died = [&] { return !launch.alive() || !recorder.alive(); };
  // Up: the world (ground truth) and the estimator (odometry).
  if (failure.empty() && !wait_until([&] {
        watcher.value()->poll();
        return watcher.value()->have_truth() && watcher.value()->have_odometry();
      }, 60.0, died))
    failure = interrupted() ? "interrupted (signal)"
              : died()      ? "a process exited during start-up (apace-launch " + launch.how() + ")"
                     : "no ground truth and odometry within 60 s of start";
  std::uint64_t goal_sent_ns = 0;
  int goal_sends = 0;
  // apace-goal with the scenario's goal (a new goal id each time); "" when acknowledged.
  const auto send_goal = [&]() -> std::string {
    char g[96];
    std::snprintf(g, sizeof g, "%.17g,%.17g,%.17g", goal.x(), goal.y(), goal.z());
    std::vector<std::string> ga = common;
    ga.insert(ga.end(), {"--goal", g, "--wait", "20", "--linger", "1", "--id", std::to_string(++goal_sends)});
    Proc goal_proc("apace-goal", exe(o.common, "apace-goal"), ga, logs + "/apace-goal-" + std::to_string(goal_sends) + ".log");
    wait_until([&] { return !goal_proc.alive(); }, 40.0);
    if (!goal_proc.stop(SIGINT, 2.0)) return "apace-goal failed (" + goal_proc.how() + "): " + goal_proc.log_text();
    return "";
  };
  if (failure.empty()) {
    failure = send_goal();
    goal_sent_ns = monotonic_ns();
  }
  int resumes = 0;
  std::uint64_t last_resume_ns = 0;
  // Fly: at the goal (true position within tolerance, slow) for settle_s, or timeout / death.
  bool reached = false;
  double flight_s = 0;
  if (failure.empty()) {
    say("goal (" + n(goal.x()) + ", " + n(goal.y()) + ", " + n(goal.z()) + ") sent; flying (timeout " +
        n(o.common.timeout_s) + " s)");
    std::uint64_t at_goal_since = 0;
    const std::uint64_t end = goal_sent_ns + static_cast<std::uint64_t>(o.common.timeout_s * 1e9);
    while (monotonic_ns() < end) {
      if (interrupted()) {
        failure = "interrupted (signal)";
        break;
      }
      if (died()) {
        failure = !launch.alive() ? "apace-launch exited during the flight (" + launch.how() + "; see " + launch.log() + ")"
                                  : "apace-record exited during the flight (" + recorder.how() + ")";
        break;
      }
      watcher.value()->poll();
      const auto& t = watcher.value()->truth();
      const Eigen::Vector3d p(t.position_m[0], t.position_m[1], t.position_m[2]);
      const Eigen::Vector3d v(t.velocity_mps[0], t.velocity_mps[1], t.velocity_mps[2]);
      const std::uint64_t now = monotonic_ns();
      if ((p - goal).norm() <= o.goal_tolerance_m && v.norm() < 0.2) {
        if (at_goal_since == 0) at_goal_since = now;
        if (now - at_goal_since >= static_cast<std::uint64_t>(o.settle_s * 1e9)) {
          reached = true;
          flight_s = static_cast<double>(now - goal_sent_ns) * 1e-9;
          break;
        }
      } else {
        at_goal_since = 0;
      }
      // The operator's part: a failsafe hold waits for a new command; once the estimator has
      // tracked again for a second, the goal is sent again (counted in the report).
      if (o.resume_after_failsafe && watcher.value()->failsafe_hold() && watcher.value()->tracking_for(1.0) &&
          resumes < o.max_resumes && now - last_resume_ns > 3'000'000'000ull) {
        ++resumes;
        last_resume_ns = now;
        say("failsafe hold with the estimator tracking again: goal sent again (" + std::to_string(resumes) + " of at most " +
            std::to_string(o.max_resumes) + ")");
        if (auto why = send_goal(); !why.empty()) {
          failure = why;
          break;
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (!reached && failure.empty()) {
      const auto& t = watcher.value()->truth();
      failure = "timeout: not at the goal after " + n(o.common.timeout_s) + " s (vehicle at (" + n(t.position_m[0]) + ", " +
                n(t.position_m[1]) + ", " + n(t.position_m[2]) + "))";
    }
  }
  const std::string stop_failure = stop_all(launch, &recorder);
  if (failure.empty() && !stop_failure.empty()) failure = stop_failure;
  if (reached) say("at the goal after " + n(flight_s) + " s" + (resumes ? " (goal sent again after " + std::to_string(resumes) + " failsafe hold(s))" : ""));

  HilReportOptions ro;
  ro.goal_m = goal;
  ro.deadline_s = prep->deadline_s;
  ro.setpoint_rate_hz = cfg.setpoint.rate_hz;
  ro.goal_tolerance_m = o.goal_tolerance_m;
  std::ostringstream run;
  run << "\"mode\":\"sim\",\"scenario\":" << jq(scenario->name) << ",\"planner\":" << jq(o.planner)
      << ",\"vmax_mps\":" << n(vmax) << ",\"seed\":" << o.seed << ",\"reached_goal\":" << b(reached)
      << ",\"time_to_goal_s\":" << (reached ? n(flight_s) : "null") << ",\"goal_resends_after_failsafe\":" << resumes
      << ",\"failure\":" << jq(failure)
      << ",\"mcap\":" << jq(mcap) << ",\"config\":" << jq(prep->config_path) << ",\"logs\":" << jq(logs);
  HilReport rep;
  const bool reported = report(mcap, dir.string(), ro, run.str(),
                               "Closed-loop HIL: " + o.planner + " at " + n(vmax) + " m/s on " + scenario->name, &rep);
  std::cout << "MCAP log: " << mcap << "\nreport: " << (dir / "report.md").string() << ", " << (dir / "report.json").string()
            << "\nplots: " << (dir / "trajectory_top.png").string() << ", estimator_error.png, plan_times.png, "
            << "setpoint_intervals.png (same folder)\nprocess logs: " << logs << "\n";
  if (!reported && failure.empty()) failure = "no report from " + mcap;
  if (failure.empty() && rep.fail) failure = "estimator failed the evaluation rule (" + rep.fail_reason + ")";
  if (!failure.empty()) {
    say("FAILED: " + failure);
    return 1;
  }
  say("OK: goal reached, nothing crashed");
  return 0;
}

int run_hil_replay(const HilReplayOptions& o) {
  g_stop = &rt::install_stop_signals();
  auto reader = mcap::McapReader::open_file(o.log_path);
  if (!reader) {
    say(o.log_path + ": " + reader.error().message);
    return 2;
  }
  auto summary = reader->read_summary();
  if (!summary) {
    say(o.log_path + ": " + summary.error().message + " (apace-log recover makes a complete copy)");
    return 2;
  }
  std::vector<std::string> topics;
  bool frames = false;
  for (const auto& c : summary->channels) {
    if (c.topic == "rt/apace/camera/frames") frames = true;
    if (c.topic == "rt/apace/camera/frames" || c.topic == rt::kGroundTruthTopic || c.topic == "rt/apace/goal" ||
        c.topic == rt::MessageTraits<rt::msg::Imu>::kTopic)
      topics.push_back(c.topic);
  }
  if (!frames) {
    say(o.log_path + ": no rt/apace/camera/frames to replay");
    return 2;
  }
  double log_s = 0;
  if (summary->statistics)
    log_s = static_cast<double>(summary->statistics->message_end_time - summary->statistics->message_start_time) * 1e-9;
  const fs::path dir = fs::absolute(o.common.out_dir);
  auto prep = prepare(o.common, [&](rt::ProcessConfig& c) {
    c.launch.sim = false;
    c.launch.cyphal_bus.clear();
    c.sim.setpoint_input = "dds";
    c.setpoint.link.kind = "none";
    c.flight.autopilot_link = "none";
    c.vio.source = "camera_topic";
    // Deterministic: the three processes on the conductor's simulated clock (lock-step).
    if (o.deterministic) c.clock.source = "lockstep";
  });
  if (!prep) {
    say(prep.error().message);
    return 2;
  }
  const rt::ProcessConfig& cfg = prep->cfg;
  const std::string logs = cfg.log_dir, mcap = (dir / "replay.mcap").string();
  say("replay of " + o.log_path + " (" + n(log_s) + " s) through apace-vio, apace-planner, apace-setpoint; DDS domain " +
      std::to_string(cfg.dds.domain_id) + "; report folder " + dir.string());
  auto procs = start_recorder_and_launch(o.common, *prep, mcap);
  if (!procs) return 1;
  const std::vector<std::string>& common = procs->common;
  Proc &recorder = *procs->recorder, &launch = *procs->launch;
  std::string failure = procs->failure;
  if (failure.empty() && !wait_until([&] { return launch.log_has("started apace-setpoint"); }, 20.0, [&] { return !launch.alive(); }))
    failure = "apace-launch did not start its processes (" + launch.how() + ")";
  if (failure.empty()) {
    std::string joined;
    for (const auto& t : topics) joined += (joined.empty() ? "" : ",") + t;
    std::vector<std::string> ra{o.log_path};
    ra.insert(ra.end(), common.begin(), common.end());
    ra.insert(ra.end(), {"--topics", joined, "--wait", "20"});
    if (o.deterministic)  // apace-replay conducts the steps; the processes end on its end command
      ra.insert(ra.end(), {"--deterministic", "--processes", "apace-vio,apace-planner,apace-setpoint", "--tail", "1"});
    else if (o.as_fast_as_possible) ra.push_back("--as-fast-as-possible");
    else ra.insert(ra.end(), {"--rate", n(o.rate)});
    Proc replay("apace-replay", exe(o.common, "apace-replay"), ra, logs + "/apace-replay.log");
    const double budget = o.common.timeout_s > 0 ? o.common.timeout_s : 60.0 + (o.as_fast_as_possible ? log_s : log_s / o.rate) * 2;
    wait_until([&] { return !replay.alive(); }, budget, [&] { return !launch.alive() && !o.deterministic; });
    if (o.deterministic) wait_until([&] { return !launch.alive(); }, 30.0, [] { return false; });
    if (interrupted()) failure = "interrupted (signal)";
    else if (!launch.alive() && !(o.deterministic && launch.clean()))
      failure = "apace-launch exited during the replay (" + launch.how() + "; see " + launch.log() + ")";
    else if (replay.alive()) failure = "replay not done within " + n(budget) + " s";
    if (!replay.stop(SIGINT, 5.0) && failure.empty()) failure = "apace-replay failed (" + replay.how() + "; see " + replay.log() + ")";
    std::this_thread::sleep_for(std::chrono::seconds(1));  // the last pairs through the VO and the planner
  }
  const std::string stop_failure = stop_all(launch, &recorder);
  if (failure.empty() && !stop_failure.empty()) failure = stop_failure;
  HilReportOptions ro;
  ro.deadline_s = prep->deadline_s;
  ro.setpoint_rate_hz = cfg.setpoint.rate_hz;
  std::ostringstream run;
  run << "\"mode\":\"replay\",\"source_log\":" << jq(fs::absolute(o.log_path).string()) << ",\"rate\":"
      << (o.as_fast_as_possible ? "null" : n(o.rate)) << ",\"as_fast_as_possible\":" << b(o.as_fast_as_possible)
      << ",\"deterministic\":" << b(o.deterministic) << ",\"failure\":" << jq(failure) << ",\"mcap\":" << jq(mcap)
      << ",\"config\":" << jq(prep->config_path) << ",\"logs\":" << jq(logs);
  HilReport rep;
  const bool reported = report(mcap, dir.string(), ro, run.str(), "HIL replay of " + fs::path(o.log_path).filename().string(), &rep);
  std::cout << "MCAP log: " << mcap << "\nreport: " << (dir / "report.md").string() << "\nplots: " << dir.string()
            << "/*.png\nprocess logs: " << logs << "\n";
  if (!reported && failure.empty()) failure = "no report from " + mcap;
  if (!failure.empty()) {
    say("FAILED: " + failure);
    return 1;
  }
  say("OK: replay done, nothing crashed");
  return 0;
}

}  // namespace apace::hil

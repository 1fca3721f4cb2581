// Closed-loop HIL acceptance run (label integration; opt-in: APACE_HIL_ACCEPTANCE=1, as
// it renders and runs the VO in real time for about a minute): config/rt-hil.yaml as shipped
// (the paper room, APACE at the scenario's 2 m/s, visual odometry on the rendered pairs), its
// relative paths made absolute and its DDS domain the test's (APACE_HIL_CONFIG: a variant). The goal is the scenario's;
// the true vehicle must come within kGoalToleranceM of it. Prints the final distance, the
// VO error against the simulator's ground truth and the setpoint modes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>

#include "rt_observer.hpp"

namespace apace::rt::testing {
namespace {

constexpr double kGoal[3] = {9.0, 0.0, 1.3};  // scenarios/paper_room.yaml
constexpr double kGoalToleranceM = 0.5;
constexpr double kFlightTimeoutS = 60.0;

class Watcher {
 public:
  explicit Watcher(std::uint32_t domain) {
    auto p = Participant::create({domain, udp_config()});
    if (!p) {
      ADD_FAILURE() << p.error().message;
      return;
    }
    p_ = std::move(*p);
    odom_topic_ = must(Topic<msg::Odometry>::create(p_));
    gt_topic_ = must(Topic<msg::Odometry>::create(p_, kGroundTruthTopic));
    sp_topic_ = must(Topic<msg::Setpoint>::create(p_));
    odom_reader_ = must(Reader<msg::Odometry>::create(p_, odom_topic_));
    gt_reader_ = must(Reader<msg::Odometry>::create(p_, gt_topic_));
    sp_reader_ = must(Reader<msg::Setpoint>::create(p_, sp_topic_));
    ok_ = true;
  }
  bool ok() const { return ok_; }
  void poll() {
    msg::Odometry o{};
    for (auto r = odom_reader_.take(o); r && *r; r = odom_reader_.take(o)) odom.push_back(o);
    for (auto r = gt_reader_.take(o); r && *r; r = gt_reader_.take(o)) truth[o.header.stamp_ns] = o;
    msg::Setpoint s{};
    for (auto r = sp_reader_.take(s); r && *r; r = sp_reader_.take(s)) setpoints.push_back(s);
  }
  template <class Pred>
  bool wait_for(Pred&& pred, double timeout_s) {
    const std::uint64_t end = monotonic_ns() + static_cast<std::uint64_t>(timeout_s * 1e9);
    while (monotonic_ns() < end) {
      poll();
      if (pred()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    poll();
    return pred();
  }
  std::vector<msg::Odometry> odom;
  std::map<std::uint64_t, msg::Odometry> truth;  // by stamp (the render time of the pair)
  std::vector<msg::Setpoint> setpoints;

 private:
  bool ok_ = false;
  Participant p_;
  Topic<msg::Odometry> odom_topic_, gt_topic_;
  Topic<msg::Setpoint> sp_topic_;
  Reader<msg::Odometry> odom_reader_, gt_reader_;
  Reader<msg::Setpoint> sp_reader_;
};

double to_goal(const double p[3]) {
  return std::sqrt((p[0] - kGoal[0]) * (p[0] - kGoal[0]) + (p[1] - kGoal[1]) * (p[1] - kGoal[1]) +
                   (p[2] - kGoal[2]) * (p[2] - kGoal[2]));
}

void replace(std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
}

TEST(HilAcceptance, PaperRoomAt2mpsReachesTheGoal) {
  if (std::getenv("APACE_HIL_ACCEPTANCE") == nullptr) GTEST_SKIP() << "opt-in: APACE_HIL_ACCEPTANCE=1";
  ProcessHarness h;
  const std::uint32_t domain = test_domain(31);
  const std::string src = std::string(APACE_SOURCE_DIR) + "/config/";
  // APACE_HIL_CONFIG: a variant of rt-hil.yaml (same relative paths) to compare settings.
  const char* variant = std::getenv("APACE_HIL_CONFIG");
  std::string text = ProcessHarness::read(variant != nullptr ? std::string(variant) : src + "rt-hil.yaml");
  replace(text, "scenario: ../", "scenario: " + src + "../");
  replace(text, "schedule: schedule.yaml", "schedule: " + src + "schedule.yaml");
  replace(text, "log_dir: out/rt-hil", "log_dir: " + (h.dir() / "histograms").string());
  replace(text, "domain_id: 0", "domain_id: " + std::to_string(domain));
  replace(text, "udp_config: cyclonedds.xml", "udp_config: " + src + "cyclonedds.xml");
  replace(text, "shm_config: cyclonedds-shm.xml", "shm_config: " + src + "cyclonedds-shm.xml");
  replace(text, "calibration: camera_calibration.yaml", "calibration: " + src + "camera_calibration.yaml");
  replace(text, "planner_config: planner.yaml", "planner_config: " + src + "planner.yaml");
  const std::string cfg = (h.dir() / "rt-hil.yaml").string();
  std::ofstream(cfg) << text;

  Watcher w(domain);
  ASSERT_TRUE(w.ok());
  const std::vector<std::string> args{"--config", cfg, "--duration", "120"};
  const pid_t sim = h.start("apace-sim", args);
  const pid_t vio = h.start("apace-vio", args);
  const pid_t planner = h.start("apace-planner", args);
  const pid_t setpoint = h.start("apace-setpoint", args);
  const auto tracking = [](const msg::Odometry& o) {
    return o.estimator_state == static_cast<std::uint8_t>(msg::EstimatorState::kTracking);
  };
  ASSERT_TRUE(w.wait_for([&] { return !w.odom.empty() && tracking(w.odom.back()) && !w.setpoints.empty(); }, 30.0))
      << h.all_logs();
  const pid_t g = h.start("apace-goal", {"--config", cfg, "--goal", "9,0,1.3", "--id", "5", "--wait", "20"});
  ASSERT_TRUE(w.wait_for([&] { return !h.running(g); }, 25.0)) << h.all_logs();
  ASSERT_EQ(h.stop(g), 0) << h.all_logs();
  const std::uint64_t goal_ns = monotonic_ns();
  const std::size_t odom_from = w.odom.size();

  // Until the vehicle is at the goal and at rest, or the timeout.
  const auto arrived = [&] {
    if (w.truth.empty()) return false;
    const msg::Odometry& t = w.truth.rbegin()->second;
    return to_goal(t.position_m) < kGoalToleranceM &&
           std::hypot(t.velocity_mps[0], t.velocity_mps[1], t.velocity_mps[2]) < 0.2;
  };
  const bool reached = w.wait_for(arrived, kFlightTimeoutS);
  const double flight_s = static_cast<double>(monotonic_ns() - goal_ns) * 1e-9;
  w.wait_for([] { return false; }, 1.0);
  for (pid_t pid : {setpoint, planner, vio, sim}) EXPECT_EQ(h.stop(pid), 0);
  // The setpoint counters and the flight-state transitions, from the logs (stopped children
  // are no longer the harness's; their log files are).
  const std::string logs = h.all_logs();
  const auto line_at = [&](std::size_t at) { return logs.substr(at, logs.find('\n', at) - at); };
  if (const auto at = logs.find("apace-setpoint level=info msg=\"stopped: "); at != std::string::npos)
    std::printf("%s\n", line_at(at).c_str());
  for (auto at = logs.find("msg=\"flight state "); at != std::string::npos; at = logs.find("msg=\"flight state ", at + 1))
    std::printf("%s\n", line_at(at).c_str());
  for (auto at = logs.find("msg=\"start from the odometry"); at != std::string::npos;
       at = logs.find("msg=\"start from the odometry", at + 1))
    std::printf("%s\n", line_at(at).c_str());

  double max_err = 0.0, sum_err = 0.0, final_err = 0.0;
  int compared = 0, lost = 0;
  for (std::size_t i = odom_from; i < w.odom.size(); ++i) {
    const msg::Odometry& o = w.odom[i];
    if (!tracking(o)) ++lost;
    const auto it = w.truth.find(o.header.stamp_ns);
    if (it == w.truth.end()) continue;
    const double* t = it->second.position_m;
    final_err = std::hypot(o.position_m[0] - t[0], o.position_m[1] - t[1], o.position_m[2] - t[2]);
    max_err = std::max(max_err, final_err);
    sum_err += final_err;
    ++compared;
  }
  std::map<int, int> modes;
  double max_step = 0.0;
  for (std::size_t i = 0; i < w.setpoints.size(); ++i) {
    ++modes[w.setpoints[i].mode];
    if (i == 0) continue;
    const double* a = w.setpoints[i].position_m;
    const double* b = w.setpoints[i - 1].position_m;
    max_step = std::max(max_step, std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]));
  }
  ASSERT_FALSE(w.truth.empty());
  const double final_to_goal = to_goal(w.truth.rbegin()->second.position_m);
  std::printf(
      "hil acceptance: %s after %.1f s, vehicle %.2f m from the goal; VO error max %.2f mean %.2f final %.2f m over %d "
      "frames (%d not tracking); setpoints tracking %d rejoining %d holding %d idle %d, max step %.3f m\n",
      reached ? "reached" : "NOT reached", flight_s, final_to_goal, max_err, compared ? sum_err / compared : 0.0,
      final_err, compared, lost, modes[0], modes[3], modes[1], modes[2], max_step);
  EXPECT_TRUE(reached) << "vehicle " << final_to_goal << " m from the goal after " << flight_s << " s\n"
                       << h.all_logs();
}

}  // namespace
}  // namespace apace::rt::testing

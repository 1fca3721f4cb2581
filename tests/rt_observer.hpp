#pragma once
// The integration tests' own DDS participants: Observer sends goals and bad messages and
// collects the setpoints, trajectories and loop status the processes publish; FlightWatcher
// collects what the closed HIL loop publishes (odometry, ground truth, setpoints, features).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <thread>
#include <vector>

#include "apace/rt/messages.hpp"
#include "apace/rt/periodic_loop.hpp"
#include "rt_process_harness.hpp"
#include "rt_test_support.hpp"

namespace apace::rt::testing {

// The value of a start-up result that must succeed (a failure is a test failure).
template <class T>
T must(Result<T>&& r) {
  if (!r) {
    ADD_FAILURE() << r.error().message;
    return T{};
  }
  return std::move(r).value();
}

// poll() every `period` until pred() holds or timeout_s passed; pred() after a last poll().
template <class Poll, class Pred>
bool poll_until(Poll&& poll, Pred&& pred, double timeout_s, std::chrono::milliseconds period) {
  const std::uint64_t end = monotonic_ns() + static_cast<std::uint64_t>(timeout_s * 1e9);
  while (monotonic_ns() < end) {
    poll();
    if (pred()) return true;
    std::this_thread::sleep_for(period);
  }
  poll();
  return pred();
}

// Takes everything from `reader` into `add` (one call per sample).
template <class T, class Add>
void take_all(Reader<T>& reader, T& sample, Add&& add) {
  for (auto r = reader.take(sample); r && *r; r = reader.take(sample)) add(sample);
}

class Observer {
 public:
  Observer(std::uint32_t domain, const std::string& config) {
    auto p = Participant::create({domain, config});
    if (!p) {
      ADD_FAILURE() << p.error().message;
      return;
    }
    p_ = std::move(*p);
    sp_topic_ = must(Topic<msg::Setpoint>::create(p_));
    traj_topic_ = must(Topic<msg::Trajectory>::create(p_));
    goal_topic_ = must(Topic<msg::Goal>::create(p_));
    odom_topic_ = must(Topic<msg::Odometry>::create(p_));
    status_topic_ = must(Topic<msg::LoopStatus>::create(p_));
    sp_reader_ = must(Reader<msg::Setpoint>::create(p_, sp_topic_));
    traj_reader_ = must(Reader<msg::Trajectory>::create(p_, traj_topic_));
    status_reader_ = must(Reader<msg::LoopStatus>::create(p_, status_topic_));
    goal_writer_ = must(Writer<msg::Goal>::create(p_, goal_topic_));
    ok_ = true;
  }
  bool ok() const { return ok_; }

  void poll() {
    if (!ok_) return;
    msg::Setpoint sp{};
    for (;;) {
      auto r = sp_reader_.take(sp);
      if (!r || !*r) break;
      setpoints_.push_back(sp);
      received_ns_.push_back(monotonic_ns());
    }
    msg::Trajectory t{};
    for (;;) {
      auto r = traj_reader_.take(t);
      if (!r || !*r) break;
      if (check(t) == Rejection::kNone && t.header.stamp_ns > last_traj_stamp_ns_) last_traj_stamp_ns_ = t.header.stamp_ns;
    }
    msg::LoopStatus s{};
    for (;;) {
      auto r = status_reader_.take(s);
      if (!r || !*r) break;
      statuses_.push_back(s);
    }
  }
  template <class Pred>
  bool wait_for(Pred&& pred, double timeout_s) {
    return poll_until([&] { poll(); }, pred, timeout_s, std::chrono::milliseconds(2));
  }
  void collect_for(double s) {
    wait_for([] { return false; }, s);
  }
  // apace-setpoint publishes (idle at the odometry) and apace-planner reads goals.
  bool wait_ready(double timeout_s) {
    return wait_for([&] { return !setpoints_.empty() && goal_writer_.matched_readers() >= 1; }, timeout_s);
  }

  void send_goal(double x, double y, double z, std::uint32_t id) {
    msg::Goal g{};
    stamp(g.header, msg::kFrameMapEnu, id, monotonic_ns());
    g.goal_id = id;
    g.command = static_cast<std::uint8_t>(msg::GoalCommand::kFlyTo);
    g.position_m[0] = x;
    g.position_m[1] = y;
    g.position_m[2] = z;
    EXPECT_TRUE(goal_writer_.write(g));
  }
  void send_bad_odometry(bool wrong_version) {
    if (!odom_writer_.get()) odom_writer_ = must(Writer<msg::Odometry>::create(p_, odom_topic_));
    msg::Odometry o{};
    stamp(o.header, msg::kFrameMapEnu, 1, monotonic_ns());
    o.orientation_xyzw[3] = 1.0;
    if (wrong_version)
      o.header.version = static_cast<std::uint16_t>(msg::kVersion + 1);
    else
      o.position_m[0] = std::numeric_limits<double>::quiet_NaN();
    EXPECT_TRUE(odom_writer_.write(o));
  }
  void send_bad_trajectory() {
    if (!traj_writer_.get()) traj_writer_ = must(Writer<msg::Trajectory>::create(p_, traj_topic_));
    msg::Trajectory t{};
    stamp(t.header, msg::kFrameMapEnu, 1, monotonic_ns());
    t.knot_span_s = 0.1;
    t.num_position_points = 4;
    t.position_m[1] = std::numeric_limits<double>::quiet_NaN();
    EXPECT_TRUE(traj_writer_.write(t));
  }

  void clear() {
    setpoints_.clear();
    received_ns_.clear();
    statuses_.clear();
  }
  const std::vector<msg::Setpoint>& setpoints() const { return setpoints_; }
  int tracking_count() const {
    int n = 0;
    for (const auto& s : setpoints_) n += s.mode == static_cast<std::uint8_t>(msg::SetpointMode::kTracking);
    return n;
  }
  int first_hold_index() const {
    for (std::size_t i = 0; i < setpoints_.size(); ++i)
      if (setpoints_[i].mode == static_cast<std::uint8_t>(msg::SetpointMode::kHolding)) return static_cast<int>(i);
    return -1;
  }
  double max_gap_s() const {
    double g = 0;
    for (std::size_t i = 1; i < received_ns_.size(); ++i)
      g = std::max(g, static_cast<double>(received_ns_[i] - received_ns_[i - 1]) * 1e-9);
    return g;
  }
  double max_step_m() const {
    double m = 0;
    for (std::size_t i = 1; i < setpoints_.size(); ++i) {
      double d2 = 0;
      for (int d = 0; d < 3; ++d) d2 += std::pow(setpoints_[i].position_m[d] - setpoints_[i - 1].position_m[d], 2);
      m = std::max(m, std::sqrt(d2));
    }
    return m;
  }
  void expect_all_finite() const {
    for (const auto& s : setpoints_) ASSERT_EQ(check(s), Rejection::kNone) << "setpoint seq " << s.header.seq;
  }
  std::uint64_t last_trajectory_stamp_ns() const { return last_traj_stamp_ns_; }
  // Latest loop status of `process` (zeroed when none came).
  msg::LoopStatus status_of(const char* process) const {
    msg::LoopStatus out{};
    for (const auto& s : statuses_)
      if (std::strncmp(s.process, process, sizeof s.process) == 0) out = s;
    return out;
  }
  const Writer<msg::Goal>& goal_writer() const { return goal_writer_; }
  std::uint64_t setpoint_process_dropped() const { return status_of("apace-setpoint").dropped_messages; }

 private:
  bool ok_ = false;
  Participant p_;
  Topic<msg::Setpoint> sp_topic_;
  Topic<msg::Trajectory> traj_topic_;
  Topic<msg::Goal> goal_topic_;
  Topic<msg::Odometry> odom_topic_;
  Topic<msg::LoopStatus> status_topic_;
  Reader<msg::Setpoint> sp_reader_;
  Reader<msg::Trajectory> traj_reader_;
  Reader<msg::LoopStatus> status_reader_;
  Writer<msg::Goal> goal_writer_;
  Writer<msg::Odometry> odom_writer_;
  Writer<msg::Trajectory> traj_writer_;
  std::vector<msg::Setpoint> setpoints_;
  std::vector<std::uint64_t> received_ns_;
  std::vector<msg::LoopStatus> statuses_;
  std::uint64_t last_traj_stamp_ns_ = 0;
};

// The closed HIL loop seen from outside (UDP participant on the test's domain): every
// odometry sample, the simulator's ground truth by stamp, every setpoint, and the largest
// feature count apace-vio published.
class FlightWatcher {
 public:
  explicit FlightWatcher(std::uint32_t domain) {
    auto p = Participant::create({domain, udp_config()});
    if (!p) {
      ADD_FAILURE() << p.error().message;
      return;
    }
    p_ = std::move(*p);
    odom_topic_ = must(Topic<msg::Odometry>::create(p_));
    gt_topic_ = must(Topic<msg::Odometry>::create(p_, kGroundTruthTopic));
    sp_topic_ = must(Topic<msg::Setpoint>::create(p_));
    feat_topic_ = must(Topic<msg::Features>::create(p_));
    odom_reader_ = must(Reader<msg::Odometry>::create(p_, odom_topic_));
    gt_reader_ = must(Reader<msg::Odometry>::create(p_, gt_topic_));
    sp_reader_ = must(Reader<msg::Setpoint>::create(p_, sp_topic_));
    feat_reader_ = must(Reader<msg::Features>::create(p_, feat_topic_));
    ok_ = true;
  }
  bool ok() const { return ok_; }
  void poll() {
    if (!ok_) return;
    msg::Odometry o{};
    take_all(odom_reader_, o, [&](const msg::Odometry& s) { odom.push_back(s); });
    take_all(gt_reader_, o, [&](const msg::Odometry& s) { truth[s.header.stamp_ns] = s; });
    msg::Setpoint sp{};
    take_all(sp_reader_, sp, [&](const msg::Setpoint& s) { setpoints.push_back(s); });
    take_all(feat_reader_, *features_,
             [&](const msg::Features& f) { max_features = std::max<std::uint32_t>(max_features, f.count); });
  }
  template <class Pred>
  bool wait_for(Pred&& pred, double timeout_s) {
    return poll_until([&] { poll(); }, pred, timeout_s, std::chrono::milliseconds(5));
  }
  std::vector<msg::Odometry> odom;
  std::map<std::uint64_t, msg::Odometry> truth;  // by stamp (the render time of the pair)
  std::vector<msg::Setpoint> setpoints;
  std::uint32_t max_features = 0;

 private:
  bool ok_ = false;
  Participant p_;
  Topic<msg::Odometry> odom_topic_, gt_topic_;
  Topic<msg::Setpoint> sp_topic_;
  Topic<msg::Features> feat_topic_;
  Reader<msg::Odometry> odom_reader_, gt_reader_;
  Reader<msg::Setpoint> sp_reader_;
  Reader<msg::Features> feat_reader_;
  std::unique_ptr<msg::Features> features_ = std::make_unique<msg::Features>();  // large: not on the stack
};

// Goal in -> setpoints out: tracking setpoints that move towards the goal, finite, without
// jumps; then every process stops cleanly on SIGTERM and writes its histograms.
inline void expect_goal_to_setpoints(ProcessHarness& h, Observer& obs, const std::vector<pid_t>& pids,
                                     bool shm) {
  ASSERT_TRUE(obs.ok());
  ASSERT_TRUE(obs.wait_ready(scaled(15.0))) << h.all_logs();
  const double x0 = obs.setpoints().back().position_m[0];
  obs.send_goal(9.0, 0.0, 1.3, 1);
  ASSERT_TRUE(obs.wait_for([&] { return obs.tracking_count() > 150; }, scaled(15.0)))
      << obs.setpoints().size() << " setpoints, " << obs.tracking_count() << " tracking, last trajectory stamp "
      << obs.last_trajectory_stamp_ns() << ", setpoint loop status iterations "
      << obs.status_of("apace-setpoint").iterations << ", goal writer matched " << obs.goal_writer().matched_readers()
      << " loaned " << obs.goal_writer().counters().loaned << " copied " << obs.goal_writer().counters().copied
      << " planner loop iterations " << obs.status_of("apace-planner").iterations << "\n" << h.all_logs();
  obs.expect_all_finite();
  const auto& sps = obs.setpoints();
  EXPECT_GT(sps.back().position_m[0] - x0, 0.5) << "moved from x " << x0 << " to " << sps.back().position_m[0];
  EXPECT_LT(obs.max_step_m(), 0.5);
  EXPECT_GT(obs.last_trajectory_stamp_ns(), 0u);
  const msg::LoopStatus st = obs.status_of("apace-setpoint");
  EXPECT_GT(st.iterations, 0u);
  if (shm) {
    EXPECT_GT(st.loaned_writes, 0u) << "setpoints were not written through shared-memory loans";
    EXPECT_EQ(st.copied_writes, 0u);
  } else {
    EXPECT_EQ(st.loaned_writes, 0u);
    EXPECT_GT(st.copied_writes, 0u);
  }
  for (pid_t pid : pids) EXPECT_EQ(h.stop(pid), 0) << "pid " << pid << "\n" << h.all_logs();
  for (const char* name : {"apace-setpoint-loop", "apace-vio-loop", "apace-planner-plan"})
    EXPECT_TRUE(std::filesystem::exists(h.dir() / "histograms" / (std::string(name) + "-histograms.json"))) << name;
}

}  // namespace apace::rt::testing

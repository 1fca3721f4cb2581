// The HIL run report (hil/hil_report.hpp) on small synthetic MCAP logs with known content:
// the metrics come out exactly (RMSE, lost stretch, plan-time percentiles and deadline misses,
// every plan attempt once, sensor -> setpoint latency by its definition, setpoint rate and
// jitter), truth is matched by stamp or through the replayed frame's sequence number, and the
// report files and plots are written.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "apace/hil/hil_report.hpp"
#include "apace/hil/log_topics.hpp"
#include "apace/hil/mcap_writer.hpp"
#include "apace/rt/messages.hpp"
#include "apace/rt/process_config.hpp"

namespace apace::hil {
namespace {
namespace msg = rt::msg;

constexpr std::uint64_t kRealtime = 1'700'000'000'000'000'000ull;  // CLOCK_REALTIME - CLOCK_MONOTONIC
constexpr std::uint64_t kT = 10'000'000'000ull;                     // monotonic start
constexpr std::uint64_t kMs = 1'000'000ull;

std::string temp_dir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("apace_hil_report_" + std::to_string(getpid()) + "_" + name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d.string();
}

// Writes messages of the log topics with chosen log/publish times.
class LogBuilder {
 public:
  explicit LogBuilder(const std::string& path) {
    auto w = mcap::McapWriter::open(path, {});
    EXPECT_TRUE(w) << (w ? "" : w.error().message);
    writer_ = std::make_unique<mcap::McapWriter>(std::move(*w));
  }
  template <class T>
  void add(const std::string& topic, const T& sample, std::uint64_t log_ns, std::uint64_t publish_ns) {
    const LogTopic* t = find_log_topic(topic);
    ASSERT_NE(t, nullptr) << topic;
    if (!channels_.count(topic)) {
      auto s = writer_->add_schema(t->schema_name(), "ros2msg", std::string(ros2_schema_text(*t)));
      ASSERT_TRUE(s);
      auto c = writer_->add_channel(*s, topic, "cdr");
      ASSERT_TRUE(c);
      channels_[topic] = *c;
    }
    const auto bytes = cdr_.serialize(*t, &sample);
    ASSERT_TRUE(writer_->write({channels_[topic], ++seq_, log_ns, publish_ns, bytes.data(), bytes.size()}));
  }
  void close() { ASSERT_TRUE(writer_->close()); }

 private:
  std::unique_ptr<mcap::McapWriter> writer_;
  std::map<std::string, std::uint16_t> channels_;
  CdrWriter cdr_;
  std::uint32_t seq_ = 0;
};

msg::Odometry odometry(std::uint64_t stamp, std::uint64_t seq, double x, double y, double z, msg::EstimatorState st,
                       msg::OdometrySource src) {
  msg::Odometry o{};
  rt::stamp(o.header, msg::kFrameMapEnu, seq, stamp);
  o.position_m[0] = x, o.position_m[1] = y, o.position_m[2] = z;
  o.orientation_xyzw[3] = 1.0;
  o.estimator_state = static_cast<std::uint8_t>(st);
  o.source = static_cast<std::uint8_t>(src);
  return o;
}
msg::PlannerStatus status(std::uint64_t stamp, std::uint64_t plans, double time_s, std::uint32_t plan_id,
                          std::uint8_t last_status, std::uint64_t misses) {
  msg::PlannerStatus s{};
  rt::stamp(s.header, msg::kFrameMapEnu, plans, stamp);
  s.plans = plans, s.planning_time_s = time_s, s.plan_id = plan_id, s.last_status = last_status;
  s.deadline_misses = misses;
  return s;
}
std::uint64_t setpoint_stamp(int j) { return kT + static_cast<std::uint64_t>(j) * 10 * kMs + (j >= 20 ? 10 * kMs : 0); }

// Ten truth/estimate pairs 50 ms apart (errors 0.5 m on even frames, 0 on odd ones; frames 4-6
// lost), 41 setpoints (one 20 ms gap; plan 1 from the 15th, plan 2 from the 30th, one holding),
// five planner statuses (two plans, a hold, a re-sent status, a failed plan after a lost one).
void write_flight(const std::string& path, bool restamped_truth) {
  LogBuilder b(path);
  msg::Goal g{};
  rt::stamp(g.header, msg::kFrameMapEnu, 1, kT);
  g.goal_id = 7, g.command = static_cast<std::uint8_t>(msg::GoalCommand::kFlyTo);
  g.position_m[0] = 9.0, g.position_m[2] = 1.0;
  b.add("rt/apace/goal", g, kRealtime + kT, kRealtime + kT);
  for (int k = 0; k < 10; ++k) {
    const std::uint64_t stamp = kT + static_cast<std::uint64_t>(k) * 50 * kMs;
    const std::uint64_t truth_stamp = restamped_truth ? stamp - kMs : stamp;  // replayed truth: its own stamp
    const auto seq = static_cast<std::uint64_t>(k + 1);
    b.add("rt/apace/sim/ground_truth", odometry(truth_stamp, seq, k, 0, 1, msg::EstimatorState::kTracking, msg::OdometrySource::kGroundTruth),
          kRealtime + stamp + kMs, kRealtime + stamp);
    if (restamped_truth) {
      msg::CameraFrames f{};
      rt::stamp(f.header, msg::kFrameCameraLeft, seq, stamp);
      f.width_px = msg::kImageWidthPx, f.height_px = msg::kImageHeightPx;
      b.add("rt/apace/camera/frames", f, kRealtime + stamp + 2 * kMs, kRealtime + stamp);
    }
    const double e = k % 2 == 0 ? 1.0 : 0.0;
    const auto st = k >= 4 && k <= 6 ? msg::EstimatorState::kLost : msg::EstimatorState::kTracking;
    b.add("rt/apace/vio/odometry", odometry(stamp, 100 + seq, k + 0.3 * e, 0.4 * e, 1, st, msg::OdometrySource::kVisualOdometry),
          kRealtime + stamp + 30 * kMs, kRealtime + stamp + 29 * kMs);
  }
  for (int j = 0; j <= 40; ++j) {
    msg::Setpoint s{};
    rt::stamp(s.header, msg::kFrameMapEnu, static_cast<std::uint64_t>(j + 1), setpoint_stamp(j));
    s.plan_id = j < 15 ? 0 : j < 30 ? 1 : 2;
    s.mode = static_cast<std::uint8_t>(j < 15 ? msg::SetpointMode::kIdle : j == 35 ? msg::SetpointMode::kHolding
                                                                                    : msg::SetpointMode::kTracking);
    s.position_m[0] = 0.2 * j;
    b.add("rt/apace/setpoint", s, kRealtime + setpoint_stamp(j) + 100'000, kRealtime + setpoint_stamp(j) + (j == 3 ? 0 : 5000));
  }
  b.add("rt/apace/planner/status", status(kT + 140 * kMs, 1, 0.1, 1, 0, 0), kRealtime + kT + 141 * kMs, kRealtime + kT + 140 * kMs);
  b.add("rt/apace/planner/status", status(kT + 305 * kMs, 2, 0.26, 2, 0, 1), kRealtime + kT + 306 * kMs, kRealtime + kT + 305 * kMs);
  b.add("rt/apace/planner/status", status(kT + 320 * kMs, 3, 0.0, 3, 0, 1), kRealtime + kT + 321 * kMs, kRealtime + kT + 320 * kMs);
  b.add("rt/apace/planner/status", status(kT + 330 * kMs, 3, 0.26, 3, 0, 1), kRealtime + kT + 331 * kMs, kRealtime + kT + 330 * kMs);
  b.add("rt/apace/planner/status", status(kT + 500 * kMs, 5, 0.2, 3, 5, 1), kRealtime + kT + 501 * kMs, kRealtime + kT + 500 * kMs);
  b.close();
}

void expect_flight_metrics(const HilReport& r) {
  // Estimator: five errors of 0.5 m, five of 0; the last (goal error) is 0; frames 4-6 lost.
  EXPECT_EQ(r.odometry, 10u);
  EXPECT_EQ(r.matched, 10u);
  EXPECT_NEAR(r.rmse_m, std::sqrt(0.125), 1e-12);
  EXPECT_NEAR(r.goal_error_m, 0.0, 1e-12);
  EXPECT_NEAR(r.max_lost_s, 0.15, 1e-9);
  EXPECT_NEAR(r.lost_s, 0.15, 1e-9);
  EXPECT_FALSE(r.fail);
  ASSERT_TRUE(r.have_goal);
  EXPECT_NEAR(r.final_true_to_goal_m, 0.0, 1e-12);
  EXPECT_TRUE(r.reached_goal);
  // Plans: attempts at 0.1, 0.26 (over the deadline) and 0.2 s (failed); the hold and the
  // re-sent status are no attempts; one status (attempt 4) is missing.
  EXPECT_EQ(r.plan_attempts, 3u);
  EXPECT_EQ(r.plan_failures, 1u);
  EXPECT_EQ(r.plan_statuses_missing, 1u);
  EXPECT_EQ(r.deadline_misses, 1u);
  EXPECT_EQ(r.planner_reported_deadline_misses, 1u);
  EXPECT_DOUBLE_EQ(r.plan_time_s.p50, 0.2);
  EXPECT_DOUBLE_EQ(r.plan_time_s.p99, 0.26);
  EXPECT_DOUBLE_EQ(r.plan_time_s.max, 0.26);
  // Latency: plan 1 started at T+40 ms, when only the frame-0 estimate (received T+30 ms) was
  // there; its first setpoint is at T+150 ms. Plan 2 started at T+45 ms (frame 0 again); its
  // first setpoint is at T+310 ms.
  ASSERT_EQ(r.latency_s.count, 2u);
  EXPECT_NEAR(r.latency_s.min, 0.150, 1e-9);
  EXPECT_NEAR(r.latency_s.max, 0.310, 1e-9);
  EXPECT_NEAR(r.latency_s.p50, 0.150, 1e-9);
  EXPECT_NEAR(r.plan_to_setpoint_s.min, 0.005, 1e-9);
  EXPECT_NEAR(r.plan_to_setpoint_s.max, 0.010, 1e-9);
  EXPECT_NEAR(r.vo_latency_s.min, 0.030, 1e-9);
  EXPECT_NEAR(r.vo_latency_s.max, 0.030, 1e-9);
  // Setpoints: 40 intervals, 39 of 10 ms and one of 20 ms.
  EXPECT_EQ(r.setpoints, 41u);
  EXPECT_EQ(r.setpoints_idle, 15u);
  EXPECT_EQ(r.setpoints_holding, 1u);
  EXPECT_NEAR(r.setpoint_rate_hz, 40.0 / 0.41, 1e-9);
  EXPECT_NEAR(r.setpoint_interval_s.p50, 0.010, 1e-12);
  EXPECT_NEAR(r.setpoint_interval_s.max, 0.020, 1e-12);
  const double mean = 0.41 / 40.0;
  const double var = (39.0 * (0.010 - mean) * (0.010 - mean) + (0.020 - mean) * (0.020 - mean)) / 40.0;
  EXPECT_NEAR(r.setpoint_interval_s.stddev, std::sqrt(var), 1e-9);
  EXPECT_NEAR(r.setpoint_jitter_p99_s, 0.010, 1e-9);
}

TEST(HilReport, SyntheticFlightGivesExactMetrics) {
  const std::string dir = temp_dir("exact");
  const std::string path = dir + "/run.mcap";
  write_flight(path, false);
  auto log = read_hil_log(path);
  ASSERT_TRUE(log) << log.error().message;
  // The clock offset is the smallest publish - stamp over the setpoints (setpoint 3: exact).
  EXPECT_EQ(log->realtime_minus_monotonic_ns, static_cast<std::int64_t>(kRealtime));
  ASSERT_TRUE(log->goal_m);
  EXPECT_DOUBLE_EQ(log->goal_m->x(), 9.0);
  const HilReport r = analyze_hil_log(*log, HilReportOptions{});
  expect_flight_metrics(r);

  ASSERT_TRUE(write_hil_report(r, dir + "/report", "\"mode\":\"test\"", "synthetic"));
  std::ifstream f(dir + "/report/report.json");
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string json = ss.str();
  EXPECT_NE(json.find("\"deadline_misses\":1,"), std::string::npos) << json;
  EXPECT_NE(json.find("\"mode\":\"test\""), std::string::npos);
  EXPECT_NE(json.find("\"rmse_m\":0.353553"), std::string::npos) << json;
  EXPECT_TRUE(std::filesystem::exists(dir + "/report/report.md"));
  for (const char* png : {"trajectory_top.png", "estimator_error.png", "plan_times.png", "setpoint_intervals.png"}) {
    const cv::Mat img = cv::imread(dir + "/report/" + png);
    EXPECT_FALSE(img.empty()) << png;
  }
  const std::string text = hil_report_text(r);
  EXPECT_NE(text.find("deadline misses 1"), std::string::npos) << text;
  std::filesystem::remove_all(dir);
}

TEST(HilReport, ReplayedTruthIsMatchedThroughTheFrameSequence) {
  const std::string dir = temp_dir("replayed");
  const std::string path = dir + "/replay.mcap";
  write_flight(path, true);
  auto log = read_hil_log(path);
  ASSERT_TRUE(log) << log.error().message;
  expect_flight_metrics(analyze_hil_log(*log, HilReportOptions{}));
  std::filesystem::remove_all(dir);
}

TEST(HilReport, FailRulesAndEmptyLogs) {
  HilLog log;
  HilReport r = analyze_hil_log(log, HilReportOptions{});
  EXPECT_TRUE(r.fail);
  EXPECT_EQ(r.fail_reason, "no_match");
  EXPECT_TRUE(std::isnan(r.final_true_to_goal_m));
  // A goal error beyond 10 m fails; a lost stretch over 1 s fails.
  for (int k = 0; k < 30; ++k) {
    LogOdometry t;
    t.stamp_ns = kT + static_cast<std::uint64_t>(k) * 50 * kMs, t.seq = static_cast<std::uint64_t>(k + 1);
    t.p = Eigen::Vector3d(k, 0, 1);
    log.ground_truth.push_back(t);
    LogOdometry e = t;
    e.estimator_state = static_cast<std::uint8_t>(k >= 5 ? msg::EstimatorState::kLost : msg::EstimatorState::kTracking);
    log.odometry.push_back(e);
  }
  r = analyze_hil_log(log, HilReportOptions{});
  EXPECT_TRUE(r.fail);
  EXPECT_EQ(r.fail_reason, "lost");
  EXPECT_NEAR(r.max_lost_s, 25 * 0.05, 1e-9);
  log.odometry.back().p.x() += 11.0;
  r = analyze_hil_log(log, HilReportOptions{});
  EXPECT_EQ(r.fail_reason, "goal_error");
  // A file that is not MCAP is an error naming it.
  const std::string dir = temp_dir("bad");
  std::ofstream(dir + "/x.mcap") << "not mcap";
  auto bad = read_hil_log(dir + "/x.mcap");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("x.mcap"), std::string::npos);
  std::filesystem::remove_all(dir);
}

void collect_keys(const YAML::Node& node, const std::string& prefix, std::set<std::string>& out) {
  if (!node.IsMap()) return;
  for (const auto& kv : node) {
    const std::string key = prefix + kv.first.as<std::string>();
    out.insert(key);
    collect_keys(kv.second, key + ".", out);
  }
}

// (The formatter's field-for-field round trip is rt_runtime_test's
// RtProcessConfig.FormatThenParseIsTheSameConfig.)

// config/rt.yaml documents every process key; run.yaml must write each of them, so a key
// added to ProcessConfig without rt::format_process_config_yaml fails here.
TEST(HilRunConfig, RunYamlWritesEveryKeyOfRtYaml) {
  const std::string path = std::string(APACE_SOURCE_DIR) + "/config/rt.yaml";
  auto cfg = rt::load_process_config(path);
  ASSERT_TRUE(cfg) << cfg.error().message;
  std::set<std::string> documented, written;
  collect_keys(YAML::LoadFile(path), "", documented);
  collect_keys(YAML::Load(rt::format_process_config_yaml(*cfg)), "", written);
  for (const auto& k : documented) EXPECT_TRUE(written.count(k)) << "run.yaml lacks " << k;
  for (const auto& k : written) EXPECT_TRUE(documented.count(k)) << "config/rt.yaml does not document " << k;
}

}  // namespace
}  // namespace apace::hil

// apace-profile --log: the planning requests extracted from an MCAP log (written here with
// hil's writer and the logged message types), the errors for unusable logs, and a profile
// over the extracted requests (library and tool).
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <vector>

#include "apace/app/json_writer.hpp"
#include "apace/app/log_requests.hpp"
#include "apace/app/planning_inputs.hpp"
#include "apace/app/profile.hpp"
#include "apace/hil/log_topics.hpp"
#include "apace/hil/mcap_writer.hpp"
#include "apace/rt/messages.hpp"
#include "support/planner_configs.hpp"
#include "support/run_tool.hpp"

namespace {

using namespace apace;
namespace fs = std::filesystem;
namespace msg = apace::rt::msg;

const std::string kScenario = std::string(APACE_SOURCE_DIR) + "/scenarios/paper_room.yaml";
constexpr std::uint64_t kEpochNs = 1'700'000'000'000'000'000ull;  // the recorder's CLOCK_REALTIME
constexpr std::uint64_t at_s(double s) { return kEpochNs + static_cast<std::uint64_t>(s * 1e9); }

std::string temp_path(const std::string& name) {
  return (fs::temp_directory_path() / ("apace_profile_log_" + std::to_string(::getpid()) + "_" + name)).string();
}

// A log of a short flight in paper_room: odometry at 10 Hz from 1 s to 5 s along +x at
// 0.5 m/s (yaw 0.1 rad; one lost sample at 3.05 s), a fly-to goal at 1.5 s and a hold at 4.5 s,
// and planner statuses whose attempt counter moves at 0.5, 1.25, 2.0, 2.5, 3.0 and 4.8 s.
struct FlightLog {
  bool odometry = true, goals = true, status = true;
  std::string odometry_topic = "rt/apace/vio/odometry";
};

// The ground truth is Odometry_ on its own topic.
const hil::LogTopic* log_topic(const std::string& topic) {
  return topic == rt::kGroundTruthTopic ? hil::find_log_type("apace_msgs/msg/Odometry") : hil::find_log_topic(topic);
}

void write_flight_log(const std::string& path, const FlightLog& f) {
  auto w = hil::mcap::McapWriter::open(path);
  ASSERT_TRUE(w) << w.error().message;
  std::map<std::string, std::uint16_t> channel;
  for (const char* topic : {f.odometry_topic.c_str(), "rt/apace/goal", "rt/apace/planner/status"}) {
    const hil::LogTopic& t = *log_topic(topic);
    auto s = w->add_schema(t.schema_name(), "ros2msg", std::string(hil::ros2_schema_text(t)));
    ASSERT_TRUE(s);
    auto c = w->add_channel(*s, topic, "cdr");
    ASSERT_TRUE(c);
    channel[topic] = *c;
  }
  hil::CdrWriter cdr;
  std::uint32_t seq = 0;
  struct Timed {
    std::uint64_t t;
    std::string topic;
    std::vector<std::uint8_t> bytes;
  };
  std::vector<Timed> messages;
  const auto add = [&](std::uint64_t t, const std::string& topic, const void* sample) {
    const auto bytes = cdr.serialize(*log_topic(topic), sample);
    messages.push_back({t, topic, {bytes.begin(), bytes.end()}});
  };
  if (f.odometry) {
    for (int i = 0; i <= 40; ++i) {
      const double ts = 1.0 + 0.1 * i;
      msg::Odometry o{};
      rt::stamp(o.header, msg::kFrameMapEnu, static_cast<std::uint64_t>(i + 1), static_cast<std::uint64_t>(ts * 1e9));
      o.position_m[0] = -9.0 + 0.5 * (ts - 1.0);
      o.position_m[2] = 1.3;
      o.orientation_xyzw[2] = std::sin(0.05);
      o.orientation_xyzw[3] = std::cos(0.05);
      o.velocity_mps[0] = 0.5;
      o.estimator_state = static_cast<std::uint8_t>(msg::EstimatorState::kTracking);
      add(at_s(ts), f.odometry_topic, &o);
    }
    msg::Odometry lost{};
    rt::stamp(lost.header, msg::kFrameMapEnu, 99, 3'050'000'000ull);
    lost.position_m[0] = 100.0;  // would show if it were used
    lost.orientation_xyzw[3] = 1.0;
    lost.estimator_state = static_cast<std::uint8_t>(msg::EstimatorState::kLost);
    add(at_s(3.05), f.odometry_topic, &lost);
  }
  if (f.goals) {
    msg::Goal g{};
    rt::stamp(g.header, msg::kFrameMapEnu, 1, 1'500'000'000ull);
    g.goal_id = 1;
    g.command = static_cast<std::uint8_t>(msg::GoalCommand::kFlyTo);
    g.position_m[0] = 8.0;
    g.position_m[1] = 1.0;
    g.position_m[2] = 1.5;
    add(at_s(1.5), "rt/apace/goal", &g);
    g.goal_id = 2;
    g.command = static_cast<std::uint8_t>(msg::GoalCommand::kHold);
    rt::stamp(g.header, msg::kFrameMapEnu, 2, 4'500'000'000ull);
    add(at_s(4.5), "rt/apace/goal", &g);
  }
  if (f.status) {
    const std::pair<double, std::uint64_t> statuses[] = {{0.5, 1}, {1.25, 2}, {2.0, 3}, {2.1, 3},
                                                         {2.5, 4}, {3.0, 5},  {4.8, 6}};
    std::uint64_t n = 0;
    for (const auto& [ts, plans] : statuses) {
      msg::PlannerStatus s{};
      rt::stamp(s.header, msg::kFrameMapEnu, ++n, static_cast<std::uint64_t>(ts * 1e9));
      s.plans = plans;
      add(at_s(ts), "rt/apace/planner/status", &s);
    }
  }
  std::stable_sort(messages.begin(), messages.end(), [](const Timed& a, const Timed& b) { return a.t < b.t; });
  for (const Timed& m : messages) {
    ASSERT_TRUE(w->write({channel[m.topic], ++seq, m.t, m.t - 1000, m.bytes.data(), m.bytes.size()}));
  }
  ASSERT_TRUE(w->close());
}

const Eigen::Vector3d kScenarioGoal(9.0, 0.0, 1.3);

TEST(LogRequests, OneRequestPerPlannerAttemptFromTheLatestOdometryAndGoal) {
  const std::string path = temp_path("flight.mcap");
  write_flight_log(path, {});
  auto r = log_plan_requests(path, kScenarioGoal, {});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->times, "planner_status");
  EXPECT_EQ(r->goal, "log");
  EXPECT_EQ(r->odometry_topic, "rt/apace/vio/odometry");
  EXPECT_EQ(r->odometry_messages, 42u);
  EXPECT_EQ(r->rejected_odometry, 1u);  // the lost sample
  EXPECT_NEAR(r->flight_s, 4.0, 1e-9);
  EXPECT_EQ(r->planning_times, 6u);     // the repeated counter (2.1 s) is no attempt
  EXPECT_EQ(r->skipped_no_odometry, 1u);  // 0.5 s
  EXPECT_EQ(r->skipped_no_goal, 2u);      // 1.25 s (no goal yet), 4.8 s (hold)
  ASSERT_EQ(r->requests.size(), 3u);
  const double expected_t[] = {2.0, 2.5, 3.0};
  for (std::size_t i = 0; i < 3; ++i) {
    const LogRequest& q = r->requests[i];
    EXPECT_EQ(q.log_time_ns, at_s(expected_t[i]));
    EXPECT_EQ(q.goal_id, 1u);
    EXPECT_TRUE(q.request.goal_m.isApprox(Eigen::Vector3d(8.0, 1.0, 1.5)));
    // The odometry at (or just before) the attempt: x = -9 + 0.5 (t - 1), never the lost one.
    EXPECT_NEAR(q.request.start.position_m.x(), -9.0 + 0.5 * (expected_t[i] - 1.0), 1e-6) << i;
    EXPECT_NEAR(q.request.start.position_m.z(), 1.3, 1e-12);
    EXPECT_TRUE(q.request.start.velocity_mps.isApprox(Eigen::Vector3d(0.5, 0.0, 0.0)));
    EXPECT_TRUE(q.request.start.acceleration_mps2.isZero());
    EXPECT_NEAR(q.request.start_yaw_rad, 0.1, 1e-9);
  }
  EXPECT_EQ(r->plan_requests().size(), 3u);
  fs::remove(path);
}

TEST(LogRequests, EvenTimesScenarioGoalAndGroundTruth) {
  const std::string path = temp_path("even.mcap");
  write_flight_log(path, {});
  LogRequestOptions even;
  even.times = LogRequestTimes::kEven;
  even.even_count = 5;  // 1, 2, 3, 4, 5 s: before the goal, three fly-to, after the hold
  auto r = log_plan_requests(path, kScenarioGoal, even);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->times, "even");
  EXPECT_EQ(r->planning_times, 5u);
  ASSERT_EQ(r->requests.size(), 3u);
  EXPECT_EQ(r->requests[1].log_time_ns, at_s(3.0));
  fs::remove(path);

  // No goal in the log: the scenario's; start states from the simulator's ground truth.
  const std::string gt = temp_path("gt.mcap");
  FlightLog f;
  f.goals = false;
  f.odometry_topic = rt::kGroundTruthTopic;
  write_flight_log(gt, f);
  LogRequestOptions truth;
  truth.ground_truth = true;
  auto g = log_plan_requests(gt, kScenarioGoal, truth);
  ASSERT_TRUE(g) << g.error().message;
  EXPECT_EQ(g->goal, "scenario");
  EXPECT_EQ(g->odometry_topic, rt::kGroundTruthTopic);
  ASSERT_EQ(g->requests.size(), 5u);  // every attempt after the first odometry
  for (const LogRequest& q : g->requests) {
    EXPECT_TRUE(q.request.goal_m.isApprox(kScenarioGoal));
    EXPECT_EQ(q.goal_id, 0u);
  }
  // The same log has no VIO odometry: a clear error that names the topic and the flag.
  auto vio = log_plan_requests(gt, kScenarioGoal, {});
  ASSERT_FALSE(vio);
  EXPECT_NE(vio.error().message.find("no usable odometry on rt/apace/vio/odometry"), std::string::npos)
      << vio.error().message;
  EXPECT_NE(vio.error().message.find("--ground-truth"), std::string::npos);
  fs::remove(gt);
}

TEST(LogRequests, UnusableLogsGiveClearErrors) {
  const std::string none = temp_path("none.mcap");
  FlightLog f;
  f.odometry = false;
  write_flight_log(none, f);
  auto r = log_plan_requests(none, kScenarioGoal, {});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find(none + ": no usable odometry"), std::string::npos) << r.error().message;
  fs::remove(none);

  const std::string quiet = temp_path("quiet.mcap");
  f = {};
  f.status = false;
  write_flight_log(quiet, f);
  r = log_plan_requests(quiet, kScenarioGoal, {});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("no planner status or trajectory"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("--log-even"), std::string::npos);
  fs::remove(quiet);

  // A log cut off (a crash, a full disk): the reader's error with its byte offset and the hint.
  const std::string full = temp_path("full.mcap"), cut = temp_path("cut.mcap");
  write_flight_log(full, {});
  const auto size = fs::file_size(full);
  fs::copy_file(full, cut, fs::copy_options::overwrite_existing);
  fs::resize_file(cut, size / 2);
  r = log_plan_requests(cut, kScenarioGoal, {});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find(cut + ": "), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("offset "), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("apace-log recover"), std::string::npos) << r.error().message;
  fs::remove(full);
  fs::remove(cut);

  auto missing = log_plan_requests(temp_path("absent.mcap"), kScenarioGoal, {});
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("absent.mcap"), std::string::npos) << missing.error().message;

  const std::string garbage = temp_path("garbage.mcap");
  std::ofstream(garbage) << "this is not an MCAP file at all, just text\n";
  EXPECT_FALSE(log_plan_requests(garbage, kScenarioGoal, {}));
  fs::remove(garbage);
}

TEST(LogRequests, ProfileCyclesThroughTheLoggedRequests) {
  const std::string path = temp_path("profile.mcap");
  write_flight_log(path, {});
  auto inputs = load_planning_inputs(kScenario, std::nullopt);
  ASSERT_TRUE(inputs) << inputs.error().message;
  auto log = log_plan_requests(path, inputs->scenario.goal_position_m, {});
  ASSERT_TRUE(log) << log.error().message;
  auto planner = make_planner("pag", *inputs->world, apace::testing::iteration_budgets_only());
  ASSERT_TRUE(planner) << planner.error().message;
  const PlannerProfile p = profile_planner(**planner, log->plan_requests(), 4, 0.25);
  ASSERT_EQ(p.plan_ms.size(), 4u);
  EXPECT_EQ(p.failed, 0);  // every logged start is free space in paper_room
  EXPECT_FALSE(p.stages.empty());
  EXPECT_EQ(profile_planner(**planner, std::vector<PlanRequest>{}, 4, 0.25).plan_ms.size(), 0u);

  ProfileSource source;
  source.kind = "log";
  source.path = path;
  source.requests = static_cast<int>(log->requests.size());
  source.odometry_topic = log->odometry_topic;
  source.times = log->times;
  source.goal = log->goal;
  JsonWriter json;
  write_profile_json(json, machine_info(), kScenario, source, {p});
  EXPECT_NE(json.str().find("\"kind\": \"log\""), std::string::npos) << json.str();
  EXPECT_NE(json.str().find("\"log\": \"" + path + "\""), std::string::npos) << json.str();
  EXPECT_NE(json.str().find("\"requests\": 3"), std::string::npos) << json.str();
  fs::remove(path);
}

TEST(ApaceProfileLog, ToolProfilesALoggedFlight) {
  const std::string path = temp_path("tool.mcap");
  write_flight_log(path, {});
  const std::string cfg = temp_path("budgets.yaml");
  std::ofstream(cfg) << apace::testing::kIterationBudgetsOnlyYaml;
  const auto r = apace::testing::run_tool("apace-profile", "--scenario " + kScenario + " --log " + path +
                                                                " --config " + cfg + " --planners pag --plans 3 --no-plot");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\"kind\": \"log\""), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"request_times\": \"planner_status\""), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"plans\": 3,"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("3 planning requests"), std::string::npos) << r.err;

  const auto gt = apace::testing::run_tool("apace-profile", "--scenario " + kScenario + " --log " + path +
                                                         " --ground-truth --planners pag --plans 1");
  EXPECT_EQ(gt.exit_code, 2);
  EXPECT_NE(gt.err.find("rt/apace/sim/ground_truth"), std::string::npos) << gt.err;
  const auto flag = apace::testing::run_tool("apace-profile", "--scenario " + kScenario + " --log-even 5 --plans 1");
  EXPECT_EQ(flag.exit_code, 2);
  EXPECT_NE(flag.err.find("need --log"), std::string::npos) << flag.err;
  fs::remove(path);
  fs::remove(cfg);
}

}  // namespace

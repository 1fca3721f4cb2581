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
#include "apace/guidance/trajectory_sampler.hpp"
#include "apace/hil/log_topics.hpp"
#include "apace/hil/mcap_writer.hpp"
#include "apace/rt/guidance_messages.hpp"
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
  double x0_m = -9.0;  // the odometry's x at 1 s
  // With trajectories (trajectory_log()): the planner's trajectories and statuses that say
  // which attempt produced which (plan_id, planning_time_s).
  std::vector<msg::Trajectory> trajectories;
  struct Status {
    double t_s;
    std::uint64_t plans;
    std::uint32_t plan_id = 0;
    double planning_time_s = 0.0;
    std::uint8_t last_status = 0;
  };
  std::vector<Status> statuses{{0.5, 1}, {1.25, 2}, {2.0, 3}, {2.1, 3}, {2.5, 4}, {3.0, 5}, {4.8, 6}};
};

// The ground truth is Odometry_ on its own topic.
const hil::LogTopic* log_topic(const std::string& topic) {
  return topic == rt::kGroundTruthTopic ? hil::find_log_type("apace_msgs/msg/Odometry") : hil::find_log_topic(topic);
}

void write_flight_log(const std::string& path, const FlightLog& f) {
  auto w = hil::mcap::McapWriter::open(path);
  ASSERT_TRUE(w) << w.error().message;
  std::map<std::string, std::uint16_t> channel;
  for (const char* topic :
       {f.odometry_topic.c_str(), "rt/apace/goal", "rt/apace/planner/status", "rt/apace/planner/trajectory"}) {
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
      o.position_m[0] = f.x0_m + 0.5 * (ts - 1.0);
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
    std::uint64_t n = 0;
    for (const FlightLog::Status& st : f.statuses) {
      msg::PlannerStatus s{};
      rt::stamp(s.header, msg::kFrameMapEnu, ++n, static_cast<std::uint64_t>(st.t_s * 1e9));
      s.plans = st.plans;
      s.plan_id = st.plan_id;
      s.planning_time_s = st.planning_time_s;
      s.last_status = st.last_status;
      add(at_s(st.t_s), "rt/apace/planner/status", &s);
    }
  }
  for (const msg::Trajectory& t : f.trajectories) {
    add(kEpochNs + t.header.stamp_ns, "rt/apace/planner/trajectory", &t);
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

// A planner trajectory along +x from x0 (speeding up: the control points' spacing grows,
// so the acceleration is not zero), at height 1.3 m and the given y, yaw 0.1 rad.
msg::Trajectory planner_trajectory(std::uint32_t plan_id, double stamp_s, double start_s, double x0, double y) {
  msg::Trajectory t{};
  rt::stamp(t.header, msg::kFrameMapEnu, plan_id, static_cast<std::uint64_t>(stamp_s * 1e9));
  t.plan_id = plan_id;
  t.goal_id = 1;
  t.start_time_ns = static_cast<std::uint64_t>(start_s * 1e9);
  t.knot_span_s = 0.5;
  t.num_position_points = 12;
  t.num_yaw_points = 12;
  for (int i = 0; i < 12; ++i) {
    t.position_m[3 * i] = x0 + 0.2 * i + 0.02 * i * i;
    t.position_m[3 * i + 1] = y;
    t.position_m[3 * i + 2] = 1.3;
    t.yaw_rad[i] = 0.1;
  }
  return t;
}

// The flight of write_flight_log with the planner's trajectories: plan 1 (published at
// 1.26 s) is current at the attempts of 2.0 s and 2.6 s; the attempt logged at 2.6 s began at
// 2.5 s (planning_time_s 0.1) and produced plan 2, whose start time (2.62 s) is its t0; plan 2
// runs 2 m to the side of the odometry, so the attempt at 3.0 s is a restart.
FlightLog trajectory_log() {
  FlightLog f;
  f.trajectories = {planner_trajectory(1, 1.26, 1.3, -8.9, 0.0), planner_trajectory(2, 2.55, 2.62, -8.6, 2.0)};
  f.statuses = {{1.25, 1, 0}, {2.0, 2, 1}, {2.6, 3, 2, 0.1}, {3.0, 4, 2, 0.0, 9}};
  return f;
}

void expect_state(const PlanRequest& r, const guidance::TrajectorySample& s, const Eigen::Vector3d& offset, int i) {
  for (int d = 0; d < 3; ++d) {
    EXPECT_NEAR(r.start.position_m[d], s.position_m[d] + offset[d], 1e-9) << i << " axis " << d;
    EXPECT_NEAR(r.start.velocity_mps[d], s.velocity_mps[d], 1e-9) << i << " axis " << d;
    EXPECT_NEAR(r.start.acceleration_mps2[d], s.acceleration_mps2[d], 1e-9) << i << " axis " << d;
  }
  EXPECT_NEAR(r.start_yaw_rad, s.yaw_rad, 1e-9) << i;
}

// apace-planner plans from its current trajectory at t0 (guidance::plan_start), not from the
// odometry with zero acceleration; the requests must do the same or they are not the
// planner's (a braking vehicle replanned from the odometry has no deceleration yet).
TEST(LogRequests, StartFromThePlannersTrajectoryAtT0LikeThePlanner) {
  const std::string path = temp_path("trajectory.mcap");
  const FlightLog f = trajectory_log();
  write_flight_log(path, f);
  auto r = log_plan_requests(path, kScenarioGoal, {});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->times, "planner_status");
  EXPECT_EQ(r->trajectory_messages, 2u);
  ASSERT_EQ(r->requests.size(), 3u);  // 1.25 s: no goal yet
  EXPECT_EQ(r->from_trajectory, 2u);
  EXPECT_EQ(r->restarts, 1u);
  EXPECT_EQ(r->from_odometry, 0u);
  const msg::Trajectory& plan1 = f.trajectories[0];
  const msg::Trajectory& plan2 = f.trajectories[1];

  // 2.0 s: plan 1 at now + expected_latency_s (0.1 s); the odometry is within 0.5 m of it.
  const LogRequest& a = r->requests[0];
  EXPECT_EQ(a.start_source, StartSource::kTrajectory);
  EXPECT_EQ(a.logged_status, 0);
  EXPECT_LT(a.start_deviation_m, 0.5);
  const guidance::TrajectorySample s_a = guidance::sample_trajectory(rt::view_of(plan1), 2'100'000'000ull);
  ASSERT_GT(Eigen::Vector3d(s_a.acceleration_mps2[0], 0, 0).norm(), 0.01);  // not the odometry's zero
  expect_state(a.request, s_a, Eigen::Vector3d::Zero(), 0);

  // Logged at 2.6 s, began at 2.5 s, produced plan 2: t0 is plan 2's start (2.62 s), on plan 1.
  const LogRequest& b = r->requests[1];
  EXPECT_EQ(b.start_source, StartSource::kTrajectory);
  EXPECT_EQ(b.log_time_ns, at_s(2.6));
  expect_state(b.request, guidance::sample_trajectory(rt::view_of(plan1), plan2.start_time_ns), Eigen::Vector3d::Zero(), 1);

  // 3.0 s (a failed attempt, logged status 9): plan 2 is 2 m from the odometry -> a restart from
  // plan 2's state at 3.1 s shifted by the deviation (measured at the odometry's stamp).
  const LogRequest& c = r->requests[2];
  EXPECT_EQ(c.start_source, StartSource::kRestart);
  EXPECT_EQ(c.logged_status, 9);
  const guidance::TrajectorySample at_odom = guidance::sample_trajectory(rt::view_of(plan2), 3'000'000'000ull);
  const Eigen::Vector3d odom_p(-9.0 + 0.5 * 2.0, 0.0, 1.3);
  const Eigen::Vector3d offset = odom_p - Eigen::Vector3d(at_odom.position_m[0], at_odom.position_m[1], at_odom.position_m[2]);
  EXPECT_NEAR(c.start_deviation_m, offset.norm(), 1e-9);
  expect_state(c.request, guidance::sample_trajectory(rt::view_of(plan2), 3'100'000'000ull), offset, 2);

  // The process config's latency moves t0; --log-odometry-start gives the old odometry starts.
  LogRequestOptions later;
  later.expected_latency_s = 0.3;
  auto l = log_plan_requests(path, kScenarioGoal, later);
  ASSERT_TRUE(l) << l.error().message;
  expect_state(l->requests[0].request, guidance::sample_trajectory(rt::view_of(plan1), 2'300'000'000ull), Eigen::Vector3d::Zero(), 0);
  LogRequestOptions odometry;
  odometry.odometry_start = true;
  auto o = log_plan_requests(path, kScenarioGoal, odometry);
  ASSERT_TRUE(o) << o.error().message;
  EXPECT_EQ(o->from_odometry, 3u);
  EXPECT_TRUE(o->requests[0].request.start.acceleration_mps2.isZero());
  EXPECT_NEAR(o->requests[0].request.start.position_m.x(), -8.5, 1e-6);
  fs::remove(path);
}

// Without statuses the trajectories are the attempts: each new plan's start time is its t0
// and the trajectory before it the current one.
TEST(LogRequests, TrajectoryTimesStartFromThePreviousTrajectory) {
  const std::string path = temp_path("trajonly.mcap");
  FlightLog f = trajectory_log();
  f.status = false;
  write_flight_log(path, f);
  auto r = log_plan_requests(path, kScenarioGoal, {});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->times, "trajectory");
  ASSERT_EQ(r->requests.size(), 1u);  // plan 1 (1.26 s) came before the goal
  EXPECT_EQ(r->requests[0].start_source, StartSource::kTrajectory);
  expect_state(r->requests[0].request, guidance::sample_trajectory(rt::view_of(f.trajectories[0]), f.trajectories[1].start_time_ns),
               Eigen::Vector3d::Zero(), 0);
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

// A logged vehicle that flew into the pile (odometry x = -1.75, -1.5, -1.25 m at the three
// attempts, towards the pile's west face at x = -1.3 m): the requests it cannot plan (0.2 m
// from the face heading into it; inside it) are reported per request with the planner's
// status and kept out of the timing, not mixed into it.
TEST(ApaceProfileLog, ToolListsTheRequestsAPlannerCannotPlan) {
  const std::string path = temp_path("pile.mcap");
  FlightLog f;
  f.x0_m = -2.25;
  write_flight_log(path, f);
  const std::string cfg = temp_path("pile_budgets.yaml");
  std::ofstream(cfg) << apace::testing::kIterationBudgetsOnlyYaml;
  const auto r = apace::testing::run_tool("apace-profile", "--scenario " + kScenario + " --log " + path +
                                                                " --config " + cfg + " --planners pag --plans 4 --no-plot");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\"timed_requests\": 1,"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"failed\": 0,"), std::string::npos) << r.out;  // the timed plans: request 0 only
  EXPECT_NE(r.out.find("\"odometry\": 3"), std::string::npos) << r.out;  // start_from (no trajectories logged)
  const auto entry_of = [&](const char* request) {
    const auto at = r.out.find(request);
    return at == std::string::npos ? std::string() : r.out.substr(at, r.out.find('}', at) - at);
  };
  const std::string near = entry_of("\"request\": 1,"), inside = entry_of("\"request\": 2,");
  ASSERT_FALSE(near.empty()) << r.out;
  ASSERT_FALSE(inside.empty()) << r.out;
  EXPECT_NE(near.find("\"status\": \"infeasible\""), std::string::npos) << near;
  EXPECT_NE(inside.find("\"status\": \"start_in_collision\""), std::string::npos) << inside;
  EXPECT_NE(inside.find("inside an obstacle"), std::string::npos) << inside;
  for (const std::string& e : {near, inside}) {
    EXPECT_NE(e.find("\"start_from\": \"odometry\""), std::string::npos) << e;
    EXPECT_NE(e.find("\"logged_status\": \"ok\""), std::string::npos) << e;
    EXPECT_NE(e.find("\"start_speed_mps\": 0.5"), std::string::npos) << e;
  }
  EXPECT_TRUE(entry_of("\"request\": 0,").empty()) << r.out;
  EXPECT_NE(r.err.find("request 2 (t = 2 s, start from odometry"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("failed: start_in_collision"), std::string::npos) << r.err;
  fs::remove(path);
  fs::remove(cfg);
}

}  // namespace

// Integration (label integration): the real processes (apace-vio simulated, apace-planner,
// apace-setpoint) over Cyclone DDS on loopback UDP. Goal in -> setpoints out; the planner
// killed mid-run -> the setpoints hold, not before the staleness limit; restarted ->
// tracking resumes; bad messages dropped and counted. Every process is started and stopped
// by PID with deadlines (the test's waits scaled under sanitizers: kTimeScale); how soon the
// hold begins and that the stream never pauses is rt_processes_timing_test's (label timing).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "rt_observer.hpp"

namespace apace::rt::testing {
namespace {

constexpr double kMaxTrajAgeS = 1.0;  // setpoint.max_trajectory_age_s (write_config)

TEST(RtProcesses, GoalInSetpointsOutUdp) {
  ProcessHarness h;
  const std::uint32_t domain = test_domain(1);
  const std::string cfg = h.write_config(domain);
  Observer obs(domain, udp_config());
  const std::vector<std::string> args{"--config", cfg, "--duration", "60"};
  const std::vector<pid_t> pids{h.start("apace-setpoint", args), h.start("apace-vio", args),
                                 h.start("apace-planner", args)};
  expect_goal_to_setpoints(h, obs, pids, false);
}

TEST(RtProcesses, PlannerKilledHoldsThenResumes) {
  ProcessHarness h;
  const std::uint32_t domain = test_domain(2);
  const std::string cfg = h.write_config(domain);
  Observer obs(domain, udp_config());
  const std::vector<std::string> args{"--config", cfg, "--duration", "60"};
  h.start("apace-setpoint", args);
  h.start("apace-vio", args);
  pid_t planner = h.start("apace-planner", args);
  ASSERT_TRUE(obs.wait_ready(scaled(15.0))) << h.all_logs();
  obs.send_goal(9.0, 0.0, 1.3, 1);
  ASSERT_TRUE(obs.wait_for([&] { return obs.tracking_count() > 30; }, scaled(15.0))) << h.all_logs();

  // Kill the planner without warning.
  h.stop(planner, SIGKILL, scaled(2.0));
  const std::uint64_t kill_ns = monotonic_ns();
  obs.clear();
  ASSERT_TRUE(obs.wait_for([&] { return obs.first_hold_index() >= 0; }, kMaxTrajAgeS + scaled(3.0))) << h.all_logs();
  obs.collect_for(1.0);  // braking from the test's speeds takes well under that
  const auto sps = obs.setpoints();
  const int hold = obs.first_hold_index();
  ASSERT_GE(hold, 0);
  // The hold came from the staleness limit, not before it (stamps are the loop's wake-up times).
  const std::uint64_t last_traj_ns = obs.last_trajectory_stamp_ns();
  ASSERT_GT(last_traj_ns, 0u);
  ASSERT_LT(last_traj_ns, kill_ns);
  const double hold_after_s = static_cast<double>(sps[hold].header.stamp_ns - last_traj_ns) * 1e-9;
  EXPECT_GT(hold_after_s, kMaxTrajAgeS);
  // Held from then on: braking (setpoint.hold_deceleration_mps2, 3 m/s²: the speed falls by
  // about that per second, never steps to zero), then standing at one point.
  const auto speed = [](const msg::Setpoint& s) { return std::hypot(s.velocity_mps[0], s.velocity_mps[1], s.velocity_mps[2]); };
  for (std::size_t i = static_cast<std::size_t>(hold); i < sps.size(); ++i) {
    EXPECT_EQ(sps[i].mode, static_cast<std::uint8_t>(msg::SetpointMode::kHolding));
    if (i == static_cast<std::size_t>(hold)) continue;
    const double dt = static_cast<double>(sps[i].header.stamp_ns - sps[i - 1].header.stamp_ns) * 1e-9;
    EXPECT_LE(speed(sps[i]), speed(sps[i - 1]) + 1e-9) << i;
    EXPECT_LE(speed(sps[i - 1]) - speed(sps[i]), 3.0 * std::fmin(dt, 0.25) + 1e-6) << i;
  }
  const msg::Setpoint& stood = sps.back();
  EXPECT_EQ(speed(stood), 0.0);
  for (int d = 0; d < 3; ++d) EXPECT_DOUBLE_EQ(sps[sps.size() - 2].position_m[d], stood.position_m[d]);
  const double held_x = stood.position_m[0];

  // Restart: the planner gets the goal again (transient local, the observer's writer lives on)
  // and plans from the odometry at the held point; tracking resumes towards the goal.
  planner = h.start("apace-planner", args);
  obs.clear();
  ASSERT_TRUE(obs.wait_for([&] { return obs.tracking_count() > 30; }, scaled(15.0))) << h.all_logs();
  const auto resumed = obs.setpoints();
  EXPECT_GT(resumed.back().position_m[0], held_x);
  EXPECT_LT(obs.max_step_m(), 0.5);  // no jump at the resume (setpoint.max_jump_m)
  obs.expect_all_finite();
}

TEST(RtProcesses, BadMessagesAreDroppedAndCounted) {
  ProcessHarness h;
  const std::uint32_t domain = test_domain(3);
  const std::string cfg = h.write_config(domain);
  Observer obs(domain, udp_config());
  const std::vector<std::string> args{"--config", cfg, "--duration", "60"};
  h.start("apace-setpoint", args);
  h.start("apace-vio", args);
  h.start("apace-planner", args);
  ASSERT_TRUE(obs.wait_ready(scaled(15.0))) << h.all_logs();
  obs.send_goal(9.0, 0.0, 1.3, 1);
  ASSERT_TRUE(obs.wait_for([&] { return obs.tracking_count() > 20; }, scaled(15.0))) << h.all_logs();
  // Bursts of odometry with a wrong version and with NaN, and trajectories with NaN control
  // points, interleaved with the good stream.
  for (int i = 0; i < 40; ++i) {
    obs.send_bad_odometry(i % 2 == 0);
    obs.send_bad_trajectory();
    obs.collect_for(0.01);
  }
  obs.clear();
  ASSERT_TRUE(obs.wait_for([&] { return obs.setpoint_process_dropped() > 0; }, scaled(3.0))) << h.all_logs();
  obs.collect_for(scaled(0.3));
  obs.expect_all_finite();
  EXPECT_GT(obs.tracking_count(), 10);  // still tracking the good trajectory
  EXPECT_LT(obs.max_step_m(), 0.5);
}

// A bad configuration: exit status 2 and one line naming the key, for every process.
TEST(RtProcesses, BadConfigExitsTwoNamingTheKey) {
  ProcessHarness h;
  std::string cfg = h.write_config(test_domain(7), "  max_jump_mm: 1\n");
  for (const char* name : {"apace-setpoint", "apace-vio", "apace-planner", "apace-launch"}) {
    const pid_t pid = h.start(name, {"--config", cfg});
    const std::uint64_t end = monotonic_ns() + static_cast<std::uint64_t>(scaled(10.0) * 1e9);
    while (h.running(pid) && monotonic_ns() < end) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    const std::string log = h.log_of(pid);
    EXPECT_EQ(h.stop(pid), 2) << name << ": " << log;
    EXPECT_NE(log.find("setpoint: unknown key 'max_jump_mm'"), std::string::npos) << name << ": " << log;
  }
}

// apace-launch starts the three processes, forwards SIGTERM to them, stops them by PID and
// reports where each process's histograms went.
TEST(RtProcesses, LaunchSupervisesAndForwardsSigterm) {
  ProcessHarness h;
  const std::uint32_t domain = test_domain(6);
  const std::string cfg = h.write_config(domain);
  Observer obs(domain, udp_config());
  const pid_t launch = h.start("apace-launch", {"--config", cfg, "--duration", "60"});
  ASSERT_TRUE(obs.wait_ready(scaled(15.0))) << h.all_logs();
  obs.send_goal(9.0, 0.0, 1.3, 1);
  ASSERT_TRUE(obs.wait_for([&] { return obs.tracking_count() > 20; }, scaled(15.0))) << h.all_logs();
  const std::string started = h.log_of(launch);
  std::vector<pid_t> children;
  for (const char* name : {"apace-vio", "apace-planner", "apace-setpoint"}) {
    const std::string key = std::string("started ") + name + " pid ";
    const auto at = started.find(key);
    ASSERT_NE(at, std::string::npos) << started;
    children.push_back(static_cast<pid_t>(std::stol(started.substr(at + key.size()))));
  }
  EXPECT_EQ(h.stop(launch, SIGTERM, scaled(15.0)), 0) << h.all_logs();
  for (pid_t c : children) EXPECT_NE(::kill(c, 0), 0) << "child " << c << " still runs";
  const std::string log = ProcessHarness::read(h.dir() / "apace-launch.1.log");
  EXPECT_NE(log.find("signal received: stopping"), std::string::npos) << log;
  for (const char* f : {"apace-vio-loop", "apace-planner-plan", "apace-setpoint-loop"}) {
    const std::string line = std::string(f) + " histograms: " + (h.dir() / "histograms").string() + "/" + f +
                             "-histograms.json\"";
    EXPECT_NE(log.find(line), std::string::npos) << line << "\n" << log;
  }
}

}  // namespace
}  // namespace apace::rt::testing

// Integration over iceoryx shared memory (label integration, RESOURCE_LOCK roudi): starts
// Debian's iox-roudi with config/roudi.toml, runs goal -> setpoints with --shm (samples
// written through loans), and stops RouDi by PID. Skipped when iox-roudi is not installed or
// another RouDi already runs on this machine (one per machine). The processes are stopped
// before RouDi (RouDi SIGTERMs every process still registered with it when it stops).
#include <gtest/gtest.h>

#include <regex>

#include "apace/rt/processes.hpp"
#include "rt_observer.hpp"
#include "shm_support.hpp"

namespace apace::rt::testing {
namespace {

TEST(RtShm, GoalInSetpointsOutOverSharedMemory) {
  if (const std::string why = roudi_unavailable(); !why.empty()) GTEST_SKIP() << why;
  ProcessHarness h;
  const pid_t roudi = start_roudi(h);
  ASSERT_GT(roudi, 0) << h.all_logs();

  {
    const std::uint32_t domain = test_domain(4);
    const std::string cfg = h.write_config(domain);
    // The observer stays on UDP: a process that joined iceoryx stays registered with RouDi
    // for its lifetime (Cyclone 0.10 never leaves the iceoryx runtime), and RouDi SIGTERMs
    // every registered process when it stops. The processes under test use shared memory
    // among themselves (counted loans) and reach the observer over loopback UDP.
    Observer obs(domain, udp_config());
    const std::vector<std::string> args{"--config", cfg, "--duration", "60", "--shm"};
    const std::vector<pid_t> pids{h.start("apace-setpoint", args), h.start("apace-vio", args),
                                   h.start("apace-planner", args)};
    expect_goal_to_setpoints(h, obs, pids, true);
    EXPECT_NE(h.all_logs().find("apace-setpoint level=info msg=\"transport=shm"), std::string::npos) << h.all_logs();
  }
  EXPECT_EQ(h.stop(roudi, SIGTERM, 10.0), 0) << h.all_logs();
}

// The allocation rule in the closed loop: apace-setpoint's node on the runner, guarded in every
// period after start-up, while apace-vio and apace-planner fly a goal with it over shared
// memory (every write a loan). No reader here: a UDP reader of its topics would make each write
// serialize a copy for the network, and Cyclone's copy path mallocs (rt_alloc_test.cpp); the
// node's own summary says what it flew. In a child process, so that RouDi sees every client
// leave (Cyclone never leaves the iceoryx runtime before the process exits).
TEST(RtShm, SetpointNodeAllocatesNothingPerPeriodInTheClosedLoop) {
  if (const std::string why = roudi_unavailable(); !why.empty()) GTEST_SKIP() << why;
  ProcessHarness h;
  const pid_t roudi = start_roudi(h);
  ASSERT_GT(roudi, 0) << h.all_logs();
  const std::string cfg = h.write_config(test_domain(5));
  const std::vector<std::string> args{"--config", cfg, "--duration", "60", "--shm"};
  const std::vector<pid_t> pids{h.start("apace-vio", args), h.start("apace-planner", args)};
  const pid_t node = fork_guarded_node("apace-setpoint", [] { return make_setpoint_node(); }, cfg, scaled(8.0),
                                       {.warmup_steps = 100, .min_guarded_steps = 300, .eigen = true});
  ASSERT_GT(node, 0);
  const pid_t goal = h.start("apace-goal", {"--config", cfg, "--goal", "9.0,0.0,1.3", "--id", "1", "--wait", "10"});
  EXPECT_EQ(wait_child(node, scaled(40.0)), "exit 0") << h.all_logs();
  EXPECT_EQ(h.stop(goal), 0) << h.all_logs();
  for (pid_t pid : pids) EXPECT_EQ(h.stop(pid), 0) << "pid " << pid << "\n" << h.all_logs();
  const std::string hist = ProcessHarness::read(h.dir() / "histograms" / "apace-setpoint-loop-histograms.json");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(hist, m, std::regex("\"tracking\":([0-9]+)"))) << hist;
  EXPECT_GT(std::stoll(m[1]), 150) << "tracking setpoints from the planner's trajectory\n" << hist;
  ASSERT_TRUE(std::regex_search(hist, m, std::regex("\"writes\":\\{\"loaned\":([0-9]+),\"copied\":([0-9]+)"))) << hist;
  EXPECT_GT(std::stoll(m[1]), 0) << hist;
  EXPECT_EQ(std::stoll(m[2]), 0) << hist;
  EXPECT_EQ(h.stop(roudi, SIGTERM, 10.0), 0) << h.all_logs();
}

TEST(RtShm, WithoutRoudiFallsBackToUdpWithOneWarning) {
  if (probe_roudi().running) GTEST_SKIP() << "a RouDi runs on this machine";
  ProcessHarness h;
  const std::uint32_t domain = test_domain(5);
  const std::string cfg = h.write_config(domain);
  const pid_t sp = h.start("apace-setpoint", {"--config", cfg, "--shm", "--duration", "0.5"});
  const std::uint64_t end = monotonic_ns() + 10'000'000'000ull;
  while (h.running(sp) && monotonic_ns() < end) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const std::string log = h.log_of(sp);
  EXPECT_EQ(h.stop(sp), 0) << log;
  EXPECT_NE(log.find("shared memory requested but RouDi is not running"), std::string::npos) << log;
  EXPECT_NE(log.find("transport=udp"), std::string::npos) << log;
}

}  // namespace
}  // namespace apace::rt::testing

// The allocation rule for apace-vio's node in the closed loop (label integration, RESOURCE_LOCK
// roudi): the node runs in a child of this process under the allocation guard, armed around
// every period of its loop thread after three seconds of tracking (OpenCV's calls exempt: the
// front end's rule, vio_source_alloc_test.cpp), while apace-sim renders the
// textured room over shared memory (each 600 KiB pair a loan) and apace-planner and
// apace-setpoint fly a goal on its odometry. The back end's thread (Ceres) and OpenCV's pool
// are not the loop thread and may allocate (rt/README.md), so Eigen's process-wide check stays
// off here.
#include <gtest/gtest.h>

#include <regex>

#include "apace/rt/processes.hpp"
#include "hil_test_world.hpp"
#include "rt_test_support.hpp"
#include "shm_support.hpp"
#include "support/library_call_exemption.hpp"

namespace apace::rt::testing {
namespace {

TEST(VioNodeGuard, VisualOdometryAllocatesNothingPerPeriodInTheClosedLoop) {
  if (const std::string why = roudi_unavailable(); !why.empty()) GTEST_SKIP() << why;
  if (!std::string(APACE_TEST_EMULATOR).empty()) GTEST_SKIP() << "emulated: the VO runs at 1-2 Hz, too few periods";
  ProcessHarness h;
  const pid_t roudi = start_roudi(h);
  ASSERT_GT(roudi, 0) << h.all_logs();
  const std::string cfg = write_hil_config(
      h, test_domain(6), "sim:\n  disturbance_sigma_mps2: 0.1\nvio:\n  source: camera_topic\n  rate_hz: 200\n", "0.8");
  const std::vector<std::string> args{"--config", cfg, "--duration", "60", "--shm"};
  const pid_t sim = h.start("apace-sim", args);
  ASSERT_TRUE(h.wait_for_log(sim, "scenario=", scaled(20.0))) << h.all_logs();  // rendering from now on
  apace::testing::GuardExemptLibraryCalls opencv;  // OpenCV's calls: their allocations are listed apart
  const pid_t vio = fork_guarded_node("apace-vio", [&] { return make_vio_node(&opencv); }, cfg, scaled(14.0),
                                      {.warmup_steps = 600, .min_guarded_steps = 1000, .eigen = false});
  ASSERT_GT(vio, 0);
  const std::vector<pid_t> pids{sim, h.start("apace-planner", args), h.start("apace-setpoint", args)};
  const pid_t goal = h.start("apace-goal", {"--config", cfg, "--goal", "2.0,0.0,1.3", "--id", "7", "--wait", "10"});
  EXPECT_EQ(wait_child(vio, scaled(60.0)), "exit 0") << h.all_logs();
  EXPECT_EQ(h.stop(goal), 0) << h.all_logs();
  for (pid_t pid : pids) EXPECT_EQ(h.stop(pid), 0) << "pid " << pid << "\n" << h.all_logs();
  const std::string hist = ProcessHarness::read(h.dir() / "histograms" / "apace-vio-loop-histograms.json");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(hist, m, std::regex("\"frames\":([0-9]+),\"lost_frames\":([0-9]+)"))) << hist;
  EXPECT_GT(std::stoll(m[1]), 100) << "pairs through the visual odometry\n" << hist;
  EXPECT_LT(std::stoll(m[2]), std::stoll(m[1]) / 10) << hist;
  ASSERT_TRUE(std::regex_search(hist, m, std::regex("\"writes\":\\{\"loaned\":([0-9]+),\"copied\":([0-9]+)"))) << hist;
  EXPECT_GT(std::stoll(m[1]), 100) << hist;
  EXPECT_EQ(std::stoll(m[2]), 0) << hist;
  EXPECT_EQ(h.stop(roudi, SIGTERM, 10.0), 0) << h.all_logs();
}

}  // namespace
}  // namespace apace::rt::testing

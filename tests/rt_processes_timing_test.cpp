// The real processes against the clock (label timing: not built under sanitizers, whose
// slowdown is no measure of these bounds; loose margins, this may be a shared VM). The planner
// killed mid-run: the setpoint stream never pauses and the hold begins within one period of
// setpoint.max_trajectory_age_s. rt_processes_test checks the same run functionally (hold,
// held position, resume without a jump) in every build.
#include <gtest/gtest.h>

#include "rt_observer.hpp"

namespace apace::rt::testing {
namespace {

constexpr double kPeriodS = 0.01;     // setpoint.rate_hz 100
constexpr double kMaxTrajAgeS = 1.0;  // setpoint.max_trajectory_age_s (write_config, unscaled here)

TEST(RtProcessesTiming, PlannerKilledHoldBeginsWithinOnePeriodOfTheStalenessLimit) {
  static_assert(kTimeScale == 1.0, "timing tests are not built under sanitizers");
  ProcessHarness h;
  const std::uint32_t domain = test_domain(8);
  const std::string cfg = h.write_config(domain);
  Observer obs(domain, udp_config());
  const std::vector<std::string> args{"--config", cfg, "--duration", "60"};
  h.start("apace-setpoint", args);
  h.start("apace-vio", args);
  const pid_t planner = h.start("apace-planner", args);
  ASSERT_TRUE(obs.wait_ready(15.0)) << h.all_logs();
  obs.send_goal(9.0, 0.0, 1.3, 1);
  ASSERT_TRUE(obs.wait_for([&] { return obs.tracking_count() > 30; }, 15.0)) << h.all_logs();

  h.stop(planner, SIGKILL, 2.0);
  const std::uint64_t kill_ns = monotonic_ns();
  obs.clear();
  ASSERT_TRUE(obs.wait_for([&] { return obs.first_hold_index() >= 0; }, kMaxTrajAgeS + 3.0)) << h.all_logs();
  obs.collect_for(0.3);
  const auto sps = obs.setpoints();
  const int hold = obs.first_hold_index();
  ASSERT_GE(hold, 0);
  // Setpoints never stopped: no gap longer than a few periods (loose: shared VM).
  EXPECT_LT(obs.max_gap_s(), 0.25);
  // The hold began within one period of the staleness limit (stamps are the loop's wake-up
  // times; 20 ms slack for wake-up lateness on a shared VM).
  const std::uint64_t last_traj_ns = obs.last_trajectory_stamp_ns();
  ASSERT_GT(last_traj_ns, 0u);
  ASSERT_LT(last_traj_ns, kill_ns);
  const double hold_after_s = static_cast<double>(sps[hold].header.stamp_ns - last_traj_ns) * 1e-9;
  EXPECT_GT(hold_after_s, kMaxTrajAgeS);
  EXPECT_LT(hold_after_s, kMaxTrajAgeS + kPeriodS + 0.02) << "hold began " << hold_after_s << " s after the last trajectory";
}

}  // namespace
}  // namespace apace::rt::testing

// Integration over iceoryx shared memory (label integration, RESOURCE_LOCK roudi): starts
// Debian's iox-roudi with config/roudi.toml, runs goal -> setpoints with --shm (samples
// written through loans), and stops RouDi by PID. Skipped when iox-roudi is not installed or
// another RouDi already runs on this machine (one per machine). The processes are stopped
// before RouDi (RouDi SIGTERMs every process still registered with it when it stops).
#include <gtest/gtest.h>

#include "apace/rt/shm_probe.hpp"
#include "rt_observer.hpp"

namespace apace::rt::testing {
namespace {

// RouDi and its clients must be built for the same architecture: iceoryx keeps pthread
// mutexes and condition variables in its management segment, and their layout differs
// (pthread_mutex_t is 40 bytes on x86-64, 48 on aarch64; the segment is 65758056 bytes from
// the x86-64 RouDi, 65794920 from the aarch64 one). Aarch64 clients of the host's RouDi crash
// with SIGSEGV on the first access, so cross builds run the sysroot's RouDi under the emulator.
std::string roudi_path() {
  const bool emulated = std::string(APACE_TEST_EMULATOR).size() > 0;
  return emulated ? std::string(APACE_TEST_SYSROOT) + "/usr/bin/iox-roudi" : "/usr/bin/iox-roudi";
}

TEST(RtShm, GoalInSetpointsOutOverSharedMemory) {
  const std::string roudi_exe = roudi_path();
  if (!std::filesystem::exists(roudi_exe)) GTEST_SKIP() << roudi_exe << " not installed (scripts/install-deps)";
  if (probe_roudi().running) GTEST_SKIP() << "a RouDi already runs on this machine";
  ProcessHarness h;
  const pid_t roudi = h.start_path(roudi_exe, "iox-roudi",
                                   {"-c", std::string(APACE_SOURCE_DIR) + "/config/roudi.toml", "-l", "warning"},
                                   /*target_binary=*/true);
  ASSERT_GT(roudi, 0);
  const std::uint64_t end = monotonic_ns() + 20'000'000'000ull;  // about 1 s emulated
  while (!probe_roudi().running && monotonic_ns() < end) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_TRUE(probe_roudi().running) << h.all_logs();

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

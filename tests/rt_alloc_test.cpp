// No heap allocation in the setpoint loop's steady state after start-up: taking samples, the
// generator (tracking, rejoining a trajectory that moved 1 m away, and braking to a hold when
// the odometry goes stale) and the loop itself. The counter sees malloc, so library
// allocations count. Cyclone's copy-path write (UDP, no iceoryx) mallocs its serialized
// sample (serdata of more than 256 bytes are never pooled by ddsc 0.10): those allocations
// are counted apart, bounded and reported, not hidden; the loan path over iceoryx is what
// avoids them.
#include <gtest/gtest.h>

#include "apace/guidance/setpoint_generator.hpp"
#include "apace/rt/guidance_messages.hpp"
#include "apace/rt/messages.hpp"
#include "apace/rt/periodic_loop.hpp"
#include "rt_test_support.hpp"
#include "support/alloc_counter.hpp"

namespace apace::rt {
namespace {

TEST(RtAlloc, SetpointLoopAllocatesNothingAfterStartUp) {
  auto p = Participant::create({testing::test_domain(), testing::udp_config()});
  ASSERT_TRUE(p) << p.error().message;
  auto traj_topic = Topic<msg::Trajectory>::create(*p);
  auto odom_topic = Topic<msg::Odometry>::create(*p);
  auto sp_topic = Topic<msg::Setpoint>::create(*p);
  ASSERT_TRUE(traj_topic && odom_topic && sp_topic);
  auto traj_w = Writer<msg::Trajectory>::create(*p, *traj_topic);
  auto odom_w = Writer<msg::Odometry>::create(*p, *odom_topic);
  auto traj_r = Reader<msg::Trajectory>::create(*p, *traj_topic);
  auto odom_r = Reader<msg::Odometry>::create(*p, *odom_topic);
  auto sp_w = Writer<msg::Setpoint>::create(*p, *sp_topic);
  auto sp_r = Reader<msg::Setpoint>::create(*p, *sp_topic);
  ASSERT_TRUE(traj_w && odom_w && traj_r && odom_r && sp_w && sp_r);

  msg::Trajectory traj{};
  traj.knot_span_s = 0.2;
  traj.num_position_points = 8;
  traj.num_yaw_points = 8;
  for (int i = 0; i < 8; ++i) traj.position_m[3 * i] = 0.1 * i;
  guidance::SetpointLimits limits;
  limits.max_odometry_age_ns = 20'000'000;  // 20 iterations: the stale hold within the measured run
  guidance::SetpointGenerator gen(limits);
  guidance::Setpoint next{};
  msg::Trajectory traj_in{};
  msg::Odometry odom{}, odom_in{};
  odom.orientation_xyzw[3] = 1.0;
  msg::Setpoint sp{}, sp_in{};
  ReceiveCounters rx;
  std::uint64_t seq = 0, published = 0, received = 0;
  std::uint64_t shift_at = ~0ull;  // from then on the trajectory is 1 m to the side: a rejoin
  std::uint64_t stale_at = ~0ull;  // from then on the odometry keeps its stamp: stale, a hold
  std::size_t dds_write_allocations = 0, dds_writes = 0;
  auto write = [&](auto&& f) noexcept {
    ++dds_writes;
    apace::testing::count_into(dds_write_allocations, f);
  };
  auto iteration = [&](std::uint64_t now) noexcept {
    ++seq;
    if (seq == shift_at) {
      for (int i = 0; i < 8; ++i) traj.position_m[3 * i + 1] = 1.0;
      ++traj.plan_id;
    }
    stamp(traj.header, msg::kFrameMapEnu, seq, now);
    traj.start_time_ns = now;
    if (seq < stale_at) stamp(odom.header, msg::kFrameMapEnu, seq, now);
    write([&] { (void)traj_w->write(traj); });
    write([&] { (void)odom_w->write(odom); });
    if (auto r = take_latest_valid(*traj_r, traj_in, rx); r && *r) gen.set_trajectory(view_of(traj_in));
    if (auto r = take_latest_valid(*odom_r, odom_in, rx); r && *r) gen.set_vehicle_state(vehicle_state_of(odom_in));
    if (gen.step(now, next)) to_message(next, seq, now, sp), write([&] { published += sp_w->publish([&](msg::Setpoint& out) noexcept { out = sp; }) ? 1 : 0; });
    if (auto r = take_latest_valid(*sp_r, sp_in, rx); r && *r) ++received;
  };
  // Start-up: first samples through every path (Cyclone sets up its caches).
  PeriodicLoop warm(1'000'000);
  std::atomic<bool> stop{false};
  ASSERT_TRUE(warm.run(iteration, stop, 50));
  PeriodicLoop loop(1'000'000);  // 1 kHz: the test stays short
  shift_at = seq + 100;
  stale_at = seq + 200;
  dds_write_allocations = dds_writes = 0;
  apace::testing::AllocationCounter counter;
  auto r = loop.run(iteration, stop, 300);
  const std::size_t allocations = counter.count();
  ASSERT_TRUE(r);
  EXPECT_EQ(allocations - dds_write_allocations, 0u) << "outside Cyclone's write path";
  EXPECT_LE(dds_write_allocations, 2 * dds_writes) << "Cyclone's copy-path write: more than its serialized sample";
  std::printf("setpoint loop: 0 allocations of its own; Cyclone's copy-path writes: %zu allocations in %zu writes (%s)\n",
              dds_write_allocations, dds_writes,
              apace::testing::thread_allocation_sees_malloc() ? "malloc counted" : "sanitizer build: operator new only");
  EXPECT_EQ(loop.stats().iterations, 300u);
  EXPECT_GE(published, 300u);
  EXPECT_GT(received, 200u);
  EXPECT_GT(gen.counters().tracking, 0u);
  EXPECT_EQ(gen.counters().rejoins, 1u);
  EXPECT_GT(gen.counters().rejoining, 0u);
  EXPECT_GT(gen.counters().held_stale, 50u);
  EXPECT_EQ(gen.last_reason(), guidance::HoldReason::kStaleOdometry);
  EXPECT_EQ(rx.rejected(), 0u);
}

}  // namespace
}  // namespace apace::rt

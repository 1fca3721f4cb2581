// ClockedLoop in monotonic mode over real Cyclone entities (loopback config): wake_on runs the
// body when a sample arrives rather than at the next deadline; without input the loop keeps
// its period; a body that takes nothing does not turn the loop into a busy spin past its
// deadlines' count. Periods are long against the waits so the assertions are about which
// wake-up ran the body, not about time.
#include <gtest/gtest.h>

#include <thread>

#include "apace/rt/clocked_loop.hpp"
#include "rt_test_support.hpp"

namespace apace::rt {
namespace {

using testing::test_domain;
using testing::udp_config;

struct Pipe {
  Participant p;
  Topic<msg::Goal> topic;
  Writer<msg::Goal> writer;
  Reader<msg::Goal> reader;
};

Pipe make_pipe() {
  auto p = Participant::create({test_domain(), udp_config()});
  EXPECT_TRUE(p) << (p ? "" : p.error().message);
  auto t = Topic<msg::Goal>::create(*p);
  auto w = Writer<msg::Goal>::create(*p, *t);
  auto r = Reader<msg::Goal>::create(*p, *t);
  EXPECT_TRUE(t && w && r);
  return Pipe{std::move(*p), std::move(*t), std::move(*w), std::move(*r)};
}

ClockedLoop make_loop(const Participant& p, std::int64_t period_ns, const std::atomic<bool>& interrupt) {
  auto l = ClockedLoop::create(p, "test", period_ns, ClockSettings{}, interrupt);
  EXPECT_TRUE(l);
  return std::move(*l);
}

TEST(ClockedLoopWake, BodyRunsWhenASampleArrivesNotAtTheDeadline) {
  Pipe pipe = make_pipe();
  std::atomic<bool> interrupt{false}, stop{false};
  ClockedLoop loop = make_loop(pipe.p, 5'000'000'000, interrupt);  // 5 s: far beyond the wait below
  ASSERT_TRUE(loop.wake_on(pipe.reader));
  std::thread sender([&] {
    while (pipe.writer.matched_readers() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    msg::Goal g{};
    stamp(g.header, msg::kFrameMapEnu, 7, monotonic_ns());
    EXPECT_TRUE(pipe.writer.write(g));
  });
  std::uint64_t got_seq = 0;
  auto r = loop.run([&](std::uint64_t) noexcept {
    msg::Goal g{};
    if (auto t = pipe.reader.take(g); t && *t) {
      got_seq = g.header.seq;
      stop = true;
    }
  }, stop, 3);
  sender.join();
  ASSERT_TRUE(r);
  EXPECT_EQ(got_seq, 7u);
  EXPECT_EQ(loop.stats().data_wakeups, 1u);  // a deadline wake-up would have waited 5 s
  EXPECT_EQ(loop.stats().lateness.count(), 0u);
  EXPECT_EQ(loop.stats().iterations, 1u);
}

TEST(ClockedLoopWake, WithoutInputTheLoopKeepsItsPeriod) {
  Pipe pipe = make_pipe();
  std::atomic<bool> interrupt{false}, stop{false};
  ClockedLoop loop = make_loop(pipe.p, 10'000'000, interrupt);
  ASSERT_TRUE(loop.wake_on(pipe.reader));
  int bodies = 0;
  ASSERT_TRUE(loop.run([&](std::uint64_t) noexcept { ++bodies; }, stop, 5));
  EXPECT_EQ(bodies, 5);
  EXPECT_EQ(loop.stats().data_wakeups, 0u);
  EXPECT_EQ(loop.stats().lateness.count(), 5u);  // every body at a deadline
}

TEST(ClockedLoopWake, LockstepIgnoresWakeOn) {
  Pipe pipe = make_pipe();
  std::atomic<bool> interrupt{false};
  ClockSettings lockstep;
  lockstep.source = "lockstep";
  auto l = ClockedLoop::create(pipe.p, "test", 10'000'000, lockstep, interrupt);
  ASSERT_TRUE(l);
  EXPECT_TRUE(l->wake_on(pipe.reader));  // accepted, and the gates order the inputs instead
  EXPECT_TRUE(l->lockstep());
}

}  // namespace
}  // namespace apace::rt

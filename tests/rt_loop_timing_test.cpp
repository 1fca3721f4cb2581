// rt/ periodic loop against the clock (label timing: loose bounds, this may be a shared VM).
#include <gtest/gtest.h>

#include "apace/rt/periodic_loop.hpp"

namespace apace::rt {
namespace {

TEST(RtPeriodicLoop, AbsoluteDeadlinesDoNotDrift) {
  PeriodicLoop loop(10'000'000);  // 100 Hz
  std::atomic<bool> stop{false};
  std::uint64_t first = 0, last = 0;
  const std::uint64_t start = monotonic_ns();
  auto r = loop.run([&](std::uint64_t now) {
    if (first == 0) first = now;
    last = now;
  }, stop, 100);
  ASSERT_TRUE(r);
  EXPECT_EQ(loop.stats().iterations, 100u);
  EXPECT_EQ(loop.stats().lateness.count(), 100u);
  // 100 deadlines at start + k * 10 ms: the last wake-up is ~1 s after start, whatever the
  // lateness of the ones before (no accumulation). Loose: 1 s +- 50 ms.
  const double elapsed_s = static_cast<double>(last - start) * 1e-9;
  EXPECT_GT(elapsed_s, 0.999);
  EXPECT_LT(elapsed_s, 1.05);
  // Median wake-up lateness well under a period.
  EXPECT_LT(loop.stats().lateness.quantile_upper_ns(0.5), 2'000'000);
}

TEST(RtPeriodicLoop, OverrunsAreCountedAndSkipped) {
  PeriodicLoop loop(5'000'000);
  std::atomic<bool> stop{false};
  int n = 0;
  auto r = loop.run([&](std::uint64_t) {
    if (++n == 2) (void)sleep_until_ns(monotonic_ns() + 22'000'000);  // ~4 periods of work
  }, stop, 6);
  ASSERT_TRUE(r);
  EXPECT_GE(loop.stats().overruns, 1u);
  EXPECT_GE(loop.stats().skipped, 2u);
  EXPECT_GE(loop.stats().work.max_ns(), 22'000'000);
}

}  // namespace
}  // namespace apace::rt

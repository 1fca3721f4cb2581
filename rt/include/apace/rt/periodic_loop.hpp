#pragma once
// A periodic loop on CLOCK_MONOTONIC absolute deadlines (clock_nanosleep TIMER_ABSTIME): no
// drift, and the lateness of every wake-up and the work time of every iteration land in
// fixed-bucket histograms. When an iteration overruns by more than a whole period, the
// missed wake-ups are skipped (counted) rather than run back to back.
#include <atomic>
#include <cstdint>

#include "apace/rt/histogram.hpp"
#include "apace/rt/syscall.hpp"

namespace apace::rt {

std::uint64_t monotonic_ns() noexcept;

// Sleeps until the absolute CLOCK_MONOTONIC time (EINTR retried).
SysResult<int> sleep_until_ns(std::uint64_t deadline_ns) noexcept;

struct LoopStats {
  LatencyHistogram lateness;   // wake-up time minus the deadline
  LatencyHistogram work;       // body duration
  std::uint64_t iterations = 0;
  std::uint64_t overruns = 0;  // body longer than the period
  std::uint64_t skipped = 0;   // deadlines skipped after an overrun
  std::uint64_t data_wakeups = 0;  // bodies run early because an input arrived (ClockedLoop::wake_on)
};

// The accounting of one iteration, the same for every loop (PeriodicLoop, ClockedLoop): the
// body ran from `woke` to `done` (CLOCK_MONOTONIC); work time, overruns, and the deadlines an
// overrun missed entirely are skipped (counted) so the loop does not run them back to back.
// `next` is the next deadline, already advanced past the one this iteration served.
inline void account_iteration(LoopStats& s, std::int64_t period_ns, std::uint64_t woke, std::uint64_t done,
                              std::uint64_t& next) noexcept {
  const auto period = static_cast<std::uint64_t>(period_ns);
  s.work.record(static_cast<std::int64_t>(done - woke));
  ++s.iterations;
  if (done - woke > period) ++s.overruns;
  if (done > next + period) {
    const std::uint64_t missed = (done - next) / period;
    s.skipped += missed;
    next += missed * period;
  }
}

class PeriodicLoop {
 public:
  explicit PeriodicLoop(std::int64_t period_ns) noexcept : period_ns_(period_ns) {}

  // Calls body(now_ns) every period until `stop` is set or max_iterations ran (0: no limit).
  // The first call happens one period after run() starts. Returns the first sleep error.
  template <class Body>
  SysResult<int> run(Body&& body, const std::atomic<bool>& stop, std::uint64_t max_iterations = 0) noexcept {
    std::uint64_t next = monotonic_ns() + static_cast<std::uint64_t>(period_ns_);
    while (!stop.load(std::memory_order_relaxed)) {
      if (auto s = sleep_until_ns(next); !s) return s;
      const std::uint64_t woke = monotonic_ns();
      stats_.lateness.record(static_cast<std::int64_t>(woke - next));
      body(woke);
      next += static_cast<std::uint64_t>(period_ns_);
      account_iteration(stats_, period_ns_, woke, monotonic_ns(), next);
      if (max_iterations != 0 && stats_.iterations >= max_iterations) break;
    }
    return 0;
  }

  std::int64_t period_ns() const noexcept { return period_ns_; }
  const LoopStats& stats() const noexcept { return stats_; }

 private:
  std::int64_t period_ns_;
  LoopStats stats_;
};

}  // namespace apace::rt

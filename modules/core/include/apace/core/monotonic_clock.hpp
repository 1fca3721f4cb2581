#pragma once
// Monotonic time in seconds behind an interface, so time budgets can be tested on a clock
// the test advances itself instead of on wall time.
namespace apace {

class MonotonicClock {
 public:
  virtual ~MonotonicClock() = default;
  virtual double now_s() const noexcept = 0;
};

// std::chrono::steady_clock; never allocates.
const MonotonicClock& steady_clock() noexcept;

}  // namespace apace

#include "apace/core/monotonic_clock.hpp"

#include <chrono>

namespace apace {

namespace {

class SteadyClock final : public MonotonicClock {
 public:
  double now_s() const noexcept override {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  }
};

}  // namespace

const MonotonicClock& steady_clock() noexcept {
  static const SteadyClock clock;
  return clock;
}

}  // namespace apace

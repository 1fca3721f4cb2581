#include "apace/rt/periodic_loop.hpp"

#include <time.h>

namespace apace::rt {

std::uint64_t monotonic_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ull + static_cast<std::uint64_t>(ts.tv_nsec);
}

SysResult<int> sleep_until_ns(std::uint64_t deadline_ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns / 1'000'000'000ull);
  ts.tv_nsec = static_cast<long>(deadline_ns % 1'000'000'000ull);
  return sys_call_rc("clock_nanosleep", [&] { return clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr); });
}

}  // namespace apace::rt

#include "apace/rt/setpoint_sink.hpp"

#include <cstdio>

namespace apace::rt {

namespace {
const char* state_text(std::uint8_t s) noexcept {
  switch (static_cast<msg::AutopilotLinkState>(s)) {
    case msg::AutopilotLinkState::kWaiting: return "waiting";
    case msg::AutopilotLinkState::kConnected: return "connected";
    case msg::AutopilotLinkState::kStale: return "stale";
    case msg::AutopilotLinkState::kLost: return "lost";
  }
  return "unknown";
}
}  // namespace

std::size_t describe_link_change(const msg::AutopilotStatus& before, const msg::AutopilotStatus& now, char* buf,
                                 std::size_t size) noexcept {
  if (size == 0) return 0;
  const double age_s = now.heard_age_ns < 0 ? -1.0 : static_cast<double>(now.heard_age_ns) * 1e-9;
  const int n = std::snprintf(buf, size,
                              "autopilot link %s (was %s) heard_age_s=%.3f armed=%d offboard=%d failsafe=%d "
                              "mono_us=%llu",
                              state_text(now.link_state), state_text(before.link_state), age_s, now.armed ? 1 : 0,
                              now.offboard ? 1 : 0, now.failsafe ? 1 : 0,
                              static_cast<unsigned long long>(now.header.stamp_ns / 1000));
  if (n < 0) return 0;
  return static_cast<std::size_t>(n) < size ? static_cast<std::size_t>(n) : size - 1;
}

}  // namespace apace::rt

#include "apace/drivers/setpoint_link.hpp"

#include "apace/drivers/cyphal_link.hpp"
#include "apace/drivers/px4_link.hpp"
#include "apace/rt/periodic_loop.hpp"

namespace apace::drivers {

namespace {
std::int64_t us(std::uint64_t ns) noexcept { return static_cast<std::int64_t>(ns / 1000); }
}  // namespace

SetpointEnu to_setpoint_enu(const rt::msg::Setpoint& sp) noexcept {
  SetpointEnu out;
  out.time_us = us(sp.header.stamp_ns);
  for (std::size_t i = 0; i < 3; ++i) {
    out.position_enu_m[i] = sp.position_m[i];
    out.velocity_enu_mps[i] = sp.velocity_mps[i];
    out.acceleration_enu_mps2[i] = sp.acceleration_mps2[i];
  }
  out.yaw_enu_rad = sp.yaw_rad;
  out.yaw_rate_enu_radps = sp.yaw_rate_radps;
  return out;
}

void fill_autopilot_status(rt::msg::AutopilotLinkKind kind, const AutopilotState& ap, const LinkHealth& h,
                           std::uint64_t setpoints_sent, std::uint64_t send_failures,
                           rt::msg::AutopilotStatus& out) noexcept {
  out.link = static_cast<std::uint8_t>(kind);
  out.link_state = static_cast<std::uint8_t>(h.state);  // LinkState and AutopilotLinkState share values
  out.bus_off = h.bus_off;
  out.last_heard_ns = ap.heard ? static_cast<std::uint64_t>(ap.last_heartbeat_us) * 1000u : 0u;
  out.heard_age_ns = h.heartbeat_age_us < 0 ? -1 : h.heartbeat_age_us * 1000;
  out.state_known = ap.vehicle.known;
  out.armed = ap.vehicle.armed;
  out.offboard = ap.vehicle.offboard;
  out.failsafe = ap.vehicle.failsafe;
  out.px4_arming_state = ap.vehicle.arming_state;
  out.px4_nav_state = ap.vehicle.nav_state;
  out.px4_status_timestamp_us = ap.vehicle.timestamp_us;
  out.cyphal_health = static_cast<std::uint8_t>(ap.heartbeat.health);
  out.cyphal_mode = static_cast<std::uint8_t>(ap.heartbeat.mode);
  out.cyphal_uptime_s = ap.heartbeat.uptime_s;
  out.time_offset_valid = h.time_offset_valid;
  out.time_offset_us = h.time_offset_us;
  out.setpoints_sent = setpoints_sent;
  out.send_failures = send_failures;
  out.malformed = h.counters.malformed;
}

static_assert(static_cast<int>(LinkState::kWaiting) == static_cast<int>(rt::msg::AutopilotLinkState::kWaiting) &&
              static_cast<int>(LinkState::kConnected) == static_cast<int>(rt::msg::AutopilotLinkState::kConnected) &&
              static_cast<int>(LinkState::kStale) == static_cast<int>(rt::msg::AutopilotLinkState::kStale) &&
              static_cast<int>(LinkState::kLost) == static_cast<int>(rt::msg::AutopilotLinkState::kLost));

bool LinkSetpointSink::send(const rt::msg::Setpoint& sp, std::uint64_t now_ns) noexcept {
  const SendResult r = link_->send_setpoint(to_setpoint_enu(sp), us(now_ns));
  if (r == SendResult::kOk) {
    ++sent_;
    return true;
  }
  ++failures_;
  return false;
}

void LinkSetpointSink::poll(std::uint64_t now_ns) noexcept { link_->poll(us(now_ns)); }

void LinkSetpointSink::status(std::uint64_t now_ns, rt::msg::AutopilotStatus& out) const noexcept {
  fill_autopilot_status(kind_, link_->autopilot(), link_->health(us(now_ns)), sent_, failures_, out);
}

Result<std::unique_ptr<rt::SetpointSink>> make_setpoint_sink(const rt::LinkSettings& settings,
                                                            const rt::Participant& participant) {
  const std::int64_t now_us = us(rt::monotonic_ns());
  if (settings.kind == "cyphal") {
    CyphalLinkConfig c;
    c.iface = settings.cyphal.interface;
    c.local_node_id = settings.cyphal.node_id;
    c.autopilot_node_id = settings.cyphal.autopilot_node_id;
    c.setpoint_subject_id = settings.cyphal.subject_id;
    c.mtu = settings.cyphal.mtu;
    auto link = std::make_unique<CyphalLink>();
    if (auto st = link->configure(c, now_us); !st) return Unexpected<Error>{st.error()};
    return std::unique_ptr<rt::SetpointSink>(
        std::make_unique<LinkSetpointSink>(std::move(link), rt::msg::AutopilotLinkKind::kCyphal));
  }
  if (settings.kind == "px4") {
    Px4LinkConfig c;
    c.topic_namespace = settings.px4.topic_namespace;
    c.topic_suffix = settings.px4.topic_suffix;
    c.offboard_period_us = static_cast<std::int64_t>(1e6 / settings.px4.offboard_rate_hz);
    c.stale_after_us = static_cast<std::int64_t>(settings.px4.status_timeout_s * 1e6);
    c.lost_after_us = 2 * c.stale_after_us;
    auto link = std::make_unique<Px4Link>();
    if (auto st = link->configure(participant, c, now_us); !st) return Unexpected<Error>{st.error()};
    return std::unique_ptr<rt::SetpointSink>(
        std::make_unique<LinkSetpointSink>(std::move(link), rt::msg::AutopilotLinkKind::kPx4));
  }
  return make_error(ErrorCode::kInvalidArgument, "setpoint.link.kind: no link named '" + settings.kind + "'");
}

}  // namespace apace::drivers

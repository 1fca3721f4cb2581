#pragma once
// The glue between apace-setpoint (rt/) and the autopilot links (drivers/): rt's SetpointSink
// implemented over an AutopilotLink, and the factory that builds the link named by
// setpoint.link in config/rt.yaml. rt/ never includes this; apps/rt/apace_setpoint_main.cpp
// passes make_setpoint_sink to run_setpoint.
#include <cstdint>
#include <memory>

#include "apace/drivers/autopilot_link.hpp"
#include "apace/rt/setpoint_sink.hpp"

namespace apace::drivers {

// rt's Setpoint_ (ENU, header stamp on CLOCK_MONOTONIC) to the links' SetpointEnu.
SetpointEnu to_setpoint_enu(const rt::msg::Setpoint& sp) noexcept;

// Link health and reported state into rt's AutopilotStatus_ (header left to the caller).
void fill_autopilot_status(rt::msg::AutopilotLinkKind kind, const AutopilotState& ap, const LinkHealth& h,
                           std::uint64_t setpoints_sent, std::uint64_t send_failures,
                           rt::msg::AutopilotStatus& out) noexcept;

class LinkSetpointSink final : public rt::SetpointSink {
 public:
  LinkSetpointSink(std::unique_ptr<AutopilotLink> link, rt::msg::AutopilotLinkKind kind)
      : link_(std::move(link)), kind_(kind) {}
  bool send(const rt::msg::Setpoint& sp, std::uint64_t now_ns) noexcept override;
  void poll(std::uint64_t now_ns) noexcept override;
  void status(std::uint64_t now_ns, rt::msg::AutopilotStatus& out) const noexcept override;
  const AutopilotLink& link() const noexcept { return *link_; }

 private:
  std::unique_ptr<AutopilotLink> link_;
  rt::msg::AutopilotLinkKind kind_;
  std::uint64_t sent_ = 0;
  std::uint64_t failures_ = 0;
};

// setpoint.link.kind cyphal: a CyphalLink on settings.cyphal.interface; px4: a Px4Link on
// the participant. Start-up only (opens sockets / creates DDS entities, allocates).
Result<std::unique_ptr<rt::SetpointSink>> make_setpoint_sink(const rt::LinkSettings& settings,
                                                            const rt::Participant& participant);

}  // namespace apace::drivers

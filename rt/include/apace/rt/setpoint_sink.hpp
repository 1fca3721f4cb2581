#pragma once
// The seam between apace-setpoint and an autopilot link. rt/ never depends on drivers/: the
// setpoint loop talks to this interface, drivers/ implements it over its AutopilotLinks
// (apace::setpoint_link), and the apace-setpoint main passes the factory in.
//
// Every call is made from the setpoint loop and must return at once: no allocation, no
// exceptions, no blocking. Start-up (the factory) may allocate and fail.
#include <cstdint>
#include <functional>
#include <memory>

#include "apace/core/error.hpp"
#include "apace/rt/dds.hpp"
#include "apace/rt/messages.hpp"
#include "apace/rt/process_config.hpp"

namespace apace::rt {

class SetpointSink {
 public:
  virtual ~SetpointSink() = default;
  // The setpoint just published on rt/apace/setpoint (ENU). False: not handed over this
  // time (counted in the status; the loop runs on).
  virtual bool send(const msg::Setpoint& sp, std::uint64_t now_ns) noexcept = 0;
  // Receives what arrived from the autopilot and does the link's periodic duties.
  virtual void poll(std::uint64_t now_ns) noexcept = 0;
  // Link health and the autopilot's reported state now (header left to the caller).
  virtual void status(std::uint64_t now_ns, msg::AutopilotStatus& out) const noexcept = 0;
};

// Builds the sink named by settings.kind (never called for "none"). The participant is the
// process's own (a DDS-based link, PX4 uXRCE-DDS, publishes through it).
using SetpointSinkFactory =
    std::function<Result<std::unique_ptr<SetpointSink>>(const LinkSettings& settings, const Participant& participant)>;

// One line naming a status change, for the log: "link connected", "link lost (age 2.6 s)"...
// Writes into `buf` (no allocation); returns the length.
std::size_t describe_link_change(const msg::AutopilotStatus& before, const msg::AutopilotStatus& now, char* buf,
                                 std::size_t size) noexcept;

}  // namespace apace::rt

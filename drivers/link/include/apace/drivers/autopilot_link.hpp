#pragma once
// AutopilotLink: what the setpoint process needs from an autopilot, whatever the bus.
//  - send_setpoint(): one setpoint in the project's frames (ENU/FLU); the link converts to the
//    autopilot's frames (NED/FRD) in apace/drivers/frame_conversion.hpp.
//  - poll(): handles what arrived (heartbeats, state) and periodic duties (own heartbeat).
//  - autopilot() and health(): the autopilot's last reported state and the link's health.
// Every call returns at once: nothing waits on the bus, allocates or throws after start-up.
#include <array>
#include <cstdint>

#include "apace/cyphal/messages.hpp"

namespace apace::drivers {

struct SetpointEnu {
  std::int64_t time_us = 0;  // project clock (CLOCK_MONOTONIC), converted by the link
  std::array<double, 3> position_enu_m{};
  std::array<double, 3> velocity_enu_mps{};
  std::array<double, 3> acceleration_enu_mps2{};
  double yaw_enu_rad = 0.0;
  double yaw_rate_enu_radps = 0.0;
};

enum class LinkState : std::uint8_t {
  kWaiting = 0,  // autopilot never heard yet
  kConnected,    // heartbeat within stale_after
  kStale,        // heartbeat older than stale_after
  kLost,         // heartbeat older than lost_after, or the bus is off
};
const char* link_state_name(LinkState s) noexcept;

enum class SendResult : std::uint8_t { kOk = 0, kWouldBlock, kBusOff, kIoError, kInvalid };
const char* send_result_name(SendResult r) noexcept;

// What the autopilot reports of itself beyond being alive: PX4's vehicle_status (the px4
// link). A Cyphal heartbeat carries no arming or mode state: `known` stays false there.
struct VehicleState {
  bool known = false;
  bool armed = false;     // arming_state == ARMING_STATE_ARMED (2)
  bool offboard = false;  // nav_state == NAVIGATION_STATE_OFFBOARD (14)
  bool failsafe = false;
  std::uint8_t arming_state = 0;
  std::uint8_t nav_state = 0;
  std::uint64_t timestamp_us = 0;  // the autopilot's clock (µs since its boot)
};

// The autopilot's own estimate (PX4 vehicle_odometry), in its frames (NED, FRD body).
struct VehicleOdometryNed {
  bool known = false;
  std::int64_t received_us = 0;    // local CLOCK_MONOTONIC
  std::uint64_t timestamp_us = 0;  // autopilot clock
  std::array<float, 3> position_ned_m{};
  std::array<float, 4> q_frd_to_ned_wxyz{};
  std::array<float, 3> velocity_ned_mps{};
};

struct AutopilotState {
  bool heard = false;
  std::uint8_t node_id = 0;
  cyphal::Heartbeat heartbeat;
  std::int64_t last_heartbeat_us = 0;  // local CLOCK_MONOTONIC of the last heartbeat / vehicle_status
  VehicleState vehicle;
  VehicleOdometryNed odometry;
};

struct LinkCounters {
  std::uint64_t sent_frames = 0, sent_transfers = 0;
  std::uint64_t received_frames = 0, received_transfers = 0;
  std::uint64_t dropped = 0;    // frames not sent (queue full) or transfers lost
  std::uint64_t malformed = 0;  // frames or transfers rejected (ID, tail, CRC, size)
  std::uint64_t bus_errors = 0;
};

struct LinkHealth {
  LinkState state = LinkState::kWaiting;
  bool bus_off = false;
  LinkCounters counters;
  std::int64_t heartbeat_age_us = -1;  // -1 when never heard
  bool time_offset_valid = false;  // offset estimated and recent (uavcan.time.Synchronization)
  std::int64_t time_offset_us = 0;  // autopilot clock - local CLOCK_MONOTONIC
};

// A periodic duty (own heartbeat, OffboardControlMode): true when `next_us` is due; moves it
// one period on (or a period past now after a stall, so missed periods are not replayed).
inline bool take_due(std::int64_t now_us, std::int64_t period_us, std::int64_t& next_us) noexcept {
  if (now_us < next_us) return false;
  next_us += period_us;
  if (next_us <= now_us) next_us = now_us + period_us;
  return true;
}

class AutopilotLink {
 public:
  virtual ~AutopilotLink() = default;
  virtual SendResult send_setpoint(const SetpointEnu& sp, std::int64_t now_us) noexcept = 0;
  virtual void poll(std::int64_t now_us) noexcept = 0;
  virtual const AutopilotState& autopilot() const noexcept = 0;
  virtual LinkHealth health(std::int64_t now_us) const noexcept = 0;
};

}  // namespace apace::drivers

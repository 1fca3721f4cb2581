#pragma once
// AutopilotLink over Cyphal/CAN: publishes uavcan.node.Heartbeat.1.0 (subject 7509) at 1 Hz
// and apace.SetpointNed on a configurable subject; tracks the autopilot's heartbeat and, as a
// uavcan.time.Synchronization.1.0 slave of the autopilot, the offset of the autopilot's clock.
#include <array>
#include <cstdint>
#include <string>

#include "apace/core/error.hpp"
#include "apace/cyphal/reassembler.hpp"
#include "apace/drivers/autopilot_link.hpp"
#include "apace/drivers/can_socket.hpp"

namespace apace::drivers {

struct CyphalLinkConfig {
  std::string iface = "can0";          // or unix:PATH
  std::uint8_t local_node_id = 42;
  std::uint8_t autopilot_node_id = 1;  // heartbeats from other nodes are counted, not tracked
  std::uint16_t setpoint_subject_id = cyphal::kDefaultSetpointSubjectId;
  std::uint8_t setpoint_priority = 2;  // fast
  int mtu = cyphal::kMtuFd;            // 64 (CAN FD) or 8 (classic CAN)
  std::int64_t heartbeat_period_us = 1'000'000;
  std::int64_t stale_after_us = 1'500'000;
  std::int64_t lost_after_us = 2'500'000;  // below Heartbeat OFFLINE_TIMEOUT (3 s)
  int max_frames_per_poll = 64;
};

class CyphalLink final : public AutopilotLink {
 public:
  // Validates, opens the interface, configures the reassembler. `now_us` is CLOCK_MONOTONIC.
  Status configure(const CyphalLinkConfig& config, std::int64_t now_us);

  SendResult send_setpoint(const SetpointEnu& sp, std::int64_t now_us) noexcept override;
  void poll(std::int64_t now_us) noexcept override;
  const AutopilotState& autopilot() const noexcept override { return autopilot_; }
  LinkHealth health(std::int64_t now_us) const noexcept override;

  // Test hook: the last setpoint as serialized on the bus.
  const cyphal::SetpointNed& last_sent() const noexcept { return last_sent_; }

 private:
  SendResult send_transfer(std::uint16_t subject, std::uint8_t priority, std::uint8_t* tid,
                           const std::uint8_t* payload, std::size_t size) noexcept;
  void publish_heartbeat(std::int64_t now_us) noexcept;
  void on_time_sync(const cyphal::Transfer& t, std::int64_t now_us) noexcept;

  CyphalLinkConfig config_;
  CanSocket socket_;
  cyphal::Reassembler rx_;
  AutopilotState autopilot_;
  LinkCounters counters_;
  cyphal::SetpointNed last_sent_;
  std::array<cyphal::CanFrame, 16> tx_frames_{};
  std::int64_t start_us_ = 0;
  std::int64_t next_heartbeat_us_ = 0;
  std::uint8_t heartbeat_tid_ = 0;
  std::uint8_t setpoint_tid_ = 0;
  std::uint32_t sequence_ = 0;
  bool bus_off_ = false;
  bool configured_ = false;
  // uavcan.time.Synchronization slave state (local CLOCK_MONOTONIC of the previous message).
  bool sync_prev_valid_ = false;
  std::uint8_t sync_prev_tid_ = 0;
  std::int64_t sync_prev_rx_us_ = 0;
  bool offset_valid_ = false;
  std::int64_t offset_us_ = 0;          // autopilot clock - local CLOCK_MONOTONIC
  std::int64_t offset_updated_us_ = 0;
};

}  // namespace apace::drivers

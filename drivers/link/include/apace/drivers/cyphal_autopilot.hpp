#pragma once
// The autopilot's end of the Cyphal link, for a simulated autopilot (apace-sim with
// sim.setpoint_input: cyphal): publishes uavcan.node.Heartbeat.1.0 at 1 Hz and, as the time
// master, uavcan.time.Synchronization.1.0 (its clock is the local CLOCK_MONOTONIC, so the
// CyphalLink's offset comes out ~0); receives apace.SetpointNed and hands out the latest one
// converted back to ENU (frame_conversion.hpp). poll() never blocks, allocates or throws.
#include <array>
#include <cstdint>
#include <string>

#include "apace/core/error.hpp"
#include "apace/cyphal/reassembler.hpp"
#include "apace/drivers/autopilot_link.hpp"
#include "apace/drivers/can_socket.hpp"

namespace apace::drivers {

struct CyphalAutopilotConfig {
  std::string iface;                   // SocketCAN interface or unix:PATH
  std::uint8_t node_id = 1;            // the autopilot's node-ID (CyphalLink's autopilot_node_id)
  std::uint16_t setpoint_subject_id = cyphal::kDefaultSetpointSubjectId;
  int mtu = cyphal::kMtuFd;
  std::int64_t heartbeat_period_us = 1'000'000;
  int max_frames_per_poll = 256;
};

struct CyphalAutopilotCounters {
  std::uint64_t setpoints = 0;         // apace.SetpointNed transfers decoded
  std::uint64_t malformed = 0;         // frames / transfers rejected
  std::uint64_t peer_heartbeats = 0;
  std::uint64_t send_failures = 0;     // heartbeat / sync frames not sent
};

class CyphalAutopilot {
 public:
  Status configure(const CyphalAutopilotConfig& config, std::int64_t now_us);
  // Publishes what is due and drains the receive queue; true when a new setpoint arrived.
  bool poll(std::int64_t now_us) noexcept;
  // The latest setpoint (ENU, time_us in the autopilot clock = CLOCK_MONOTONIC µs).
  const SetpointEnu& latest() const noexcept { return latest_; }
  std::uint32_t latest_sequence() const noexcept { return latest_seq_; }
  bool has_setpoint() const noexcept { return counters_.setpoints > 0; }
  const CyphalAutopilotCounters& counters() const noexcept { return counters_; }

 private:
  void send(std::uint16_t subject, std::uint8_t priority, std::uint8_t* tid, const std::uint8_t* payload,
            std::size_t size) noexcept;
  CyphalAutopilotConfig config_;
  CanSocket socket_;
  cyphal::Reassembler rx_;
  SetpointEnu latest_;
  std::uint32_t latest_seq_ = 0;
  CyphalAutopilotCounters counters_;
  std::array<cyphal::CanFrame, 4> tx_frames_{};
  std::int64_t start_us_ = 0, next_heartbeat_us_ = 0, prev_sync_us_ = 0;
  std::uint8_t heartbeat_tid_ = 0, sync_tid_ = 0;
  bool configured_ = false;
};

}  // namespace apace::drivers

#include "apace/drivers/cyphal_autopilot.hpp"

#include "apace/cyphal/messages.hpp"
#include "apace/cyphal/transfer.hpp"
#include "apace/drivers/frame_conversion.hpp"

namespace apace::drivers {

Status CyphalAutopilot::configure(const CyphalAutopilotConfig& config, std::int64_t now_us) {
  if (config.node_id > cyphal::kNodeIdMax) return make_error(ErrorCode::kInvalidArgument, "cyphal autopilot: node-ID must be in 0..127");
  if (config.setpoint_subject_id > cyphal::kSubjectIdMax || config.setpoint_subject_id == cyphal::kHeartbeatSubjectId)
    return make_error(ErrorCode::kInvalidArgument, "cyphal autopilot: setpoint subject-ID must be in 0..8191 and not 7509");
  if (config.mtu != cyphal::kMtuClassic && config.mtu != cyphal::kMtuFd)
    return make_error(ErrorCode::kInvalidArgument, "cyphal autopilot: mtu must be 8 or 64");
  if (config.heartbeat_period_us <= 0 || config.max_frames_per_poll < 1)
    return make_error(ErrorCode::kInvalidArgument, "cyphal autopilot: positive heartbeat period and frames per poll");
  cyphal::ReassemblerConfig rc;
  rc.subscriptions = {{cyphal::kHeartbeatSubjectId, 12}, {config.setpoint_subject_id, 64}};
  rc.max_sessions = 16;
  if (auto st = rx_.configure(rc); !st) return st;
  auto s = CanSocket::open(config.iface);
  if (!s) return make_error(s.error().code, s.error().message);
  socket_ = std::move(s).value();
  config_ = config;
  start_us_ = next_heartbeat_us_ = now_us;
  prev_sync_us_ = 0;
  counters_ = {};
  configured_ = true;
  return {};
}

void CyphalAutopilot::send(std::uint16_t subject, std::uint8_t priority, std::uint8_t* tid, const std::uint8_t* payload,
                           std::size_t size) noexcept {
  cyphal::MessageId id;
  id.priority = priority;
  id.subject_id = subject;
  id.source_node_id = config_.node_id;
  const std::size_t n = cyphal::encode_transfer(id, *tid, payload, size, config_.mtu, tx_frames_.data(), tx_frames_.size());
  *tid = static_cast<std::uint8_t>((*tid + 1) % cyphal::kTransferIdModulo);
  if (n == 0) {
    ++counters_.send_failures;
    return;
  }
  for (std::size_t k = 0; k < n; ++k)
    if (socket_.send(tx_frames_[k]).kind != IoKind::kOk) ++counters_.send_failures;
}

bool CyphalAutopilot::poll(std::int64_t now_us) noexcept {
  if (!configured_) return false;
  if (take_due(now_us, config_.heartbeat_period_us, next_heartbeat_us_)) {
    cyphal::Heartbeat hb;
    hb.uptime_s = static_cast<std::uint32_t>((now_us - start_us_) / 1'000'000);
    hb.mode = cyphal::Mode::kOperational;
    std::uint8_t buf[cyphal::kHeartbeatSize];
    cyphal::serialize(hb, buf, sizeof(buf));
    send(cyphal::kHeartbeatSubjectId, 4, &heartbeat_tid_, buf, sizeof(buf));
    // Time master: each message carries the time of the previous one (0 when none within 1.1 s).
    cyphal::TimeSync ts;
    ts.previous_transmission_timestamp_us =
        (prev_sync_us_ > 0 && now_us - prev_sync_us_ <= 1'100'000) ? static_cast<std::uint64_t>(prev_sync_us_) : 0;
    std::uint8_t sbuf[cyphal::kTimeSyncSize];
    cyphal::serialize(ts, sbuf, sizeof(sbuf));
    prev_sync_us_ = now_us;
    send(cyphal::kTimeSyncSubjectId, 1, &sync_tid_, sbuf, sizeof(sbuf));
  }
  bool fresh = false;
  for (int i = 0; i < config_.max_frames_per_poll; ++i) {
    cyphal::CanFrame f;
    const IoResult r = socket_.receive(&f);
    if (r.kind == IoKind::kWouldBlock || r.kind == IoKind::kClosed || r.kind == IoKind::kError) break;
    if (r.kind != IoKind::kOk) continue;
    cyphal::Transfer t;
    const cyphal::RxEvent e = rx_.accept(f, &t);
    if (e == cyphal::RxEvent::kMalformed || e == cyphal::RxEvent::kCrcError) ++counters_.malformed;
    if (e != cyphal::RxEvent::kTransfer) continue;
    if (t.id.subject_id == cyphal::kHeartbeatSubjectId) {
      ++counters_.peer_heartbeats;
      continue;
    }
    if (t.id.subject_id != config_.setpoint_subject_id) continue;
    cyphal::SetpointNed sp;
    if (!cyphal::deserialize(t.payload, t.size, &sp)) {
      ++counters_.malformed;
      continue;
    }
    const auto v3 = [](const std::array<float, 3>& a) { return Vec3{a[0], a[1], a[2]}; };
    latest_.time_us = static_cast<std::int64_t>(sp.timestamp_us);
    latest_.position_enu_m = ned_to_enu(v3(sp.position_ned_m));
    latest_.velocity_enu_mps = ned_to_enu(v3(sp.velocity_ned_mps));
    latest_.acceleration_enu_mps2 = ned_to_enu(v3(sp.acceleration_ned_mps2));
    latest_.yaw_enu_rad = yaw_ned_to_enu(sp.yaw_ned_rad);
    latest_.yaw_rate_enu_radps = yaw_rate_ned_to_enu(sp.yaw_rate_ned_radps);
    latest_seq_ = sp.sequence;
    ++counters_.setpoints;
    fresh = true;
  }
  return fresh;
}

}  // namespace apace::drivers

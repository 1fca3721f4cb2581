#include "apace/drivers/cyphal_link.hpp"

#include <time.h>

#include "apace/cyphal/transfer.hpp"
#include "apace/drivers/frame_conversion.hpp"

namespace apace::drivers {

const char* link_state_name(LinkState s) noexcept {
  switch (s) {
    case LinkState::kWaiting: return "waiting";
    case LinkState::kConnected: return "connected";
    case LinkState::kStale: return "stale";
    case LinkState::kLost: return "lost";
  }
  return "unknown";
}

const char* send_result_name(SendResult r) noexcept {
  switch (r) {
    case SendResult::kOk: return "ok";
    case SendResult::kWouldBlock: return "would_block";
    case SendResult::kBusOff: return "bus_off";
    case SendResult::kIoError: return "io_error";
    case SendResult::kInvalid: return "invalid";
  }
  return "unknown";
}

Status CyphalLink::configure(const CyphalLinkConfig& config, std::int64_t now_us) {
  if (config.local_node_id > cyphal::kNodeIdMax || config.autopilot_node_id > cyphal::kNodeIdMax) {
    return make_error(ErrorCode::kInvalidArgument, "cyphal link: node-IDs must be in 0..127");
  }
  if (config.local_node_id == config.autopilot_node_id) {
    return make_error(ErrorCode::kInvalidArgument, "cyphal link: local and autopilot node-ID are equal");
  }
  if (config.setpoint_subject_id > cyphal::kSubjectIdMax || config.setpoint_subject_id == cyphal::kHeartbeatSubjectId) {
    return make_error(ErrorCode::kInvalidArgument, "cyphal link: setpoint subject-ID must be in 0..8191 and not 7509");
  }
  if (config.setpoint_priority > cyphal::kPriorityMax) {
    return make_error(ErrorCode::kInvalidArgument, "cyphal link: priority must be in 0..7");
  }
  if (config.mtu != cyphal::kMtuClassic && config.mtu != cyphal::kMtuFd) {
    return make_error(ErrorCode::kInvalidArgument, "cyphal link: mtu must be 8 (classic CAN) or 64 (CAN FD)");
  }
  if (config.heartbeat_period_us <= 0 || config.stale_after_us <= 0 || config.lost_after_us < config.stale_after_us) {
    return make_error(ErrorCode::kInvalidArgument, "cyphal link: need 0 < stale_after <= lost_after and a positive period");
  }
  if (config.max_frames_per_poll < 1) {
    return make_error(ErrorCode::kInvalidArgument, "cyphal link: max_frames_per_poll must be >= 1");
  }
  cyphal::ReassemblerConfig rc;
  rc.subscriptions = {{cyphal::kHeartbeatSubjectId, 12}, {cyphal::kTimeSyncSubjectId, 7}};  // extents
  rc.max_sessions = 16;
  if (auto st = rx_.configure(rc); !st) return st;
  auto s = CanSocket::open(config.iface);
  if (!s) return make_error(s.error().code, s.error().message);
  socket_ = std::move(s).value();
  config_ = config;
  start_us_ = now_us;
  next_heartbeat_us_ = now_us;
  autopilot_ = AutopilotState{};
  counters_ = LinkCounters{};
  sync_prev_valid_ = false;
  offset_valid_ = false;
  configured_ = true;
  return {};
}

SendResult CyphalLink::send_transfer(std::uint16_t subject, std::uint8_t priority, std::uint8_t* tid,
                                     const std::uint8_t* payload, std::size_t size) noexcept {
  cyphal::MessageId id;
  id.priority = priority;
  id.subject_id = subject;
  id.source_node_id = config_.local_node_id;
  const std::size_t n =
      cyphal::encode_transfer(id, *tid, payload, size, config_.mtu, tx_frames_.data(), tx_frames_.size());
  if (n == 0) return SendResult::kInvalid;
  *tid = static_cast<std::uint8_t>((*tid + 1) % cyphal::kTransferIdModulo);
  for (std::size_t k = 0; k < n; ++k) {
    const IoResult r = socket_.send(tx_frames_[k]);
    if (r.kind != IoKind::kOk) {
      counters_.dropped += n - k;  // the rest of this transfer is not sent
      if (r.kind == IoKind::kWouldBlock) return bus_off_ ? SendResult::kBusOff : SendResult::kWouldBlock;
      return SendResult::kIoError;
    }
    ++counters_.sent_frames;
  }
  ++counters_.sent_transfers;
  return SendResult::kOk;
}

SendResult CyphalLink::send_setpoint(const SetpointEnu& sp, std::int64_t now_us) noexcept {
  if (!configured_) return SendResult::kInvalid;
  (void)now_us;
  cyphal::SetpointNed m;
  // In the autopilot's clock once the offset is known; the project clock until then (README).
  const std::int64_t ts = sp.time_us + (offset_valid_ ? offset_us_ : 0);
  m.timestamp_us = ts < 0 ? 0 : static_cast<std::uint64_t>(ts);
  const Vec3 p = enu_to_ned(sp.position_enu_m);
  const Vec3 v = enu_to_ned(sp.velocity_enu_mps);
  const Vec3 a = enu_to_ned(sp.acceleration_enu_mps2);
  for (std::size_t i = 0; i < 3; ++i) {
    m.position_ned_m[i] = static_cast<float>(p[i]);
    m.velocity_ned_mps[i] = static_cast<float>(v[i]);
    m.acceleration_ned_mps2[i] = static_cast<float>(a[i]);
  }
  m.yaw_ned_rad = static_cast<float>(yaw_enu_to_ned(sp.yaw_enu_rad));
  m.yaw_rate_ned_radps = static_cast<float>(yaw_rate_enu_to_ned(sp.yaw_rate_enu_radps));
  m.sequence = sequence_++;
  std::uint8_t buf[cyphal::kSetpointSize];
  cyphal::serialize(m, buf, sizeof(buf));
  last_sent_ = m;
  return send_transfer(config_.setpoint_subject_id, config_.setpoint_priority, &setpoint_tid_, buf, sizeof(buf));
}

void CyphalLink::publish_heartbeat(std::int64_t now_us) noexcept {
  cyphal::Heartbeat hb;
  const std::int64_t up = (now_us - start_us_) / 1'000'000;
  hb.uptime_s = static_cast<std::uint32_t>(up < 0 ? 0 : up);
  hb.health = bus_off_ ? cyphal::Health::kWarning : cyphal::Health::kNominal;
  hb.mode = cyphal::Mode::kOperational;
  std::uint8_t buf[cyphal::kHeartbeatSize];
  cyphal::serialize(hb, buf, sizeof(buf));
  (void)send_transfer(cyphal::kHeartbeatSubjectId, 4, &heartbeat_tid_, buf, sizeof(buf));
}

void CyphalLink::poll(std::int64_t now_us) noexcept {
  if (!configured_) return;
  if (take_due(now_us, config_.heartbeat_period_us, next_heartbeat_us_)) publish_heartbeat(now_us);
  for (int i = 0; i < config_.max_frames_per_poll; ++i) {
    cyphal::CanFrame f;
    const IoResult r = socket_.receive(&f);
    if (r.kind == IoKind::kWouldBlock || r.kind == IoKind::kClosed || r.kind == IoKind::kError) break;
    if (r.kind == IoKind::kBusOff) {
      bus_off_ = true;
      ++counters_.bus_errors;
      continue;
    }
    if (r.kind == IoKind::kBusError) {
      ++counters_.bus_errors;
      continue;
    }
    if (r.kind != IoKind::kOk) continue;
    bus_off_ = false;  // frames flow again
    ++counters_.received_frames;
    cyphal::Transfer t;
    const cyphal::RxEvent e = rx_.accept(f, &t);
    if (e == cyphal::RxEvent::kMalformed || e == cyphal::RxEvent::kCrcError) {
      ++counters_.malformed;
      continue;
    }
    if (e != cyphal::RxEvent::kTransfer) continue;
    ++counters_.received_transfers;
    if (t.id.subject_id == cyphal::kTimeSyncSubjectId && !t.id.anonymous &&
        t.id.source_node_id == config_.autopilot_node_id) {
      // Local receive time from the frame's kernel timestamp (CLOCK_REALTIME), on CLOCK_MONOTONIC.
      timespec rt{};
      ::clock_gettime(CLOCK_REALTIME, &rt);
      const std::int64_t real_now = static_cast<std::int64_t>(rt.tv_sec) * 1'000'000 + rt.tv_nsec / 1000;
      std::int64_t lag = real_now - t.timestamp_us;
      if (lag < 0 || lag > 1'000'000) lag = 0;
      on_time_sync(t, now_us - lag);
      continue;
    }
    if (t.id.subject_id != cyphal::kHeartbeatSubjectId || t.id.anonymous) continue;
    cyphal::Heartbeat hb;
    if (!cyphal::deserialize(t.payload, t.size, &hb)) {
      ++counters_.malformed;
      continue;
    }
    if (t.id.source_node_id != config_.autopilot_node_id) continue;
    autopilot_.heard = true;
    autopilot_.node_id = t.id.source_node_id;
    autopilot_.heartbeat = hb;
    autopilot_.last_heartbeat_us = now_us;
  }
}

// uavcan.time.Synchronization slave (the DSDL's algorithm without clock adjustment): a message
// carries the master's time of its previous publication; with consecutive transfer-IDs and at
// most 1.5 s between the two, offset = that time - our receive time of the previous message.
void CyphalLink::on_time_sync(const cyphal::Transfer& t, std::int64_t rx_us) noexcept {
  cyphal::TimeSync m;
  if (!cyphal::deserialize(t.payload, t.size, &m)) {
    ++counters_.malformed;
    return;
  }
  const bool consecutive = sync_prev_valid_ && t.transfer_id == ((sync_prev_tid_ + 1) % cyphal::kTransferIdModulo) &&
                           rx_us - sync_prev_rx_us_ <= 1'500'000 && rx_us > sync_prev_rx_us_;
  if (consecutive && m.previous_transmission_timestamp_us != 0) {
    offset_us_ = static_cast<std::int64_t>(m.previous_transmission_timestamp_us) - sync_prev_rx_us_;
    offset_valid_ = true;
    offset_updated_us_ = rx_us;
  }
  sync_prev_valid_ = true;
  sync_prev_tid_ = t.transfer_id;
  sync_prev_rx_us_ = rx_us;
}

LinkHealth CyphalLink::health(std::int64_t now_us) const noexcept {
  LinkHealth h;
  // The offset is trusted while synchronization messages keep coming (3 publication periods).
  h.time_offset_valid = offset_valid_ && now_us - offset_updated_us_ <= 3'000'000;
  h.time_offset_us = offset_us_;
  h.counters = counters_;
  h.counters.dropped += rx_.counters().unexpected;  // frames of transfers we could not complete
  h.bus_off = bus_off_;
  if (!autopilot_.heard) {
    h.state = bus_off_ ? LinkState::kLost : LinkState::kWaiting;
    return h;
  }
  h.heartbeat_age_us = now_us - autopilot_.last_heartbeat_us;
  if (bus_off_ || h.heartbeat_age_us > config_.lost_after_us) h.state = LinkState::kLost;
  else if (h.heartbeat_age_us > config_.stale_after_us) h.state = LinkState::kStale;
  else h.state = LinkState::kConnected;
  return h;
}

}  // namespace apace::drivers

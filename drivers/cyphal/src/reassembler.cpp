#include "apace/cyphal/reassembler.hpp"

#include <cstring>
#include <string>

#include "apace/cyphal/crc.hpp"
#include "apace/cyphal/transfer.hpp"

namespace apace::cyphal {

const char* rx_event_name(RxEvent e) noexcept {
  switch (e) {
    case RxEvent::kIncomplete: return "incomplete";
    case RxEvent::kTransfer: return "transfer";
    case RxEvent::kNotSubscribed: return "not_subscribed";
    case RxEvent::kMalformed: return "malformed";
    case RxEvent::kUnexpected: return "unexpected";
    case RxEvent::kDuplicate: return "duplicate";
    case RxEvent::kCrcError: return "crc_error";
    case RxEvent::kNoSession: return "no_session";
    case RxEvent::kNotConfigured: return "not_configured";
  }
  return "unknown";
}

Status Reassembler::configure(const ReassemblerConfig& config) {
  if (config.max_sessions < 1 || config.max_sessions > 4096) {
    return make_error(ErrorCode::kInvalidArgument, "reassembler: max_sessions must be in 1..4096");
  }
  if (config.transfer_id_timeout_us <= 0) {
    return make_error(ErrorCode::kInvalidArgument, "reassembler: transfer_id_timeout_us must be > 0");
  }
  std::size_t largest = 0;
  for (std::size_t i = 0; i < config.subscriptions.size(); ++i) {
    const auto& s = config.subscriptions[i];
    if (s.subject_id > kSubjectIdMax) {
      return make_error(ErrorCode::kInvalidArgument,
                        "reassembler: subject-ID " + std::to_string(s.subject_id) + " above 8191");
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (config.subscriptions[j].subject_id == s.subject_id) {
        return make_error(ErrorCode::kInvalidArgument,
                          "reassembler: subject-ID " + std::to_string(s.subject_id) + " subscribed twice");
      }
    }
    if (s.extent_bytes > largest) largest = s.extent_bytes;
  }
  config_ = config;
  // Each session keeps up to extent + one FD frame (padding and CRC of the last frame).
  const std::size_t cap = largest + kMtuFd;
  sessions_.assign(static_cast<std::size_t>(config.max_sessions), Session{});
  storage_.assign(cap * sessions_.size(), 0);
  for (std::size_t i = 0; i < sessions_.size(); ++i) {
    sessions_[i].buf = storage_.data() + i * cap;
    sessions_[i].cap = cap;
  }
  counters_ = RxCounters{};
  configured_ = true;
  return {};
}

std::size_t Reassembler::active_sessions() const noexcept {
  std::size_t n = 0;
  for (const auto& s : sessions_) n += s.used ? 1 : 0;
  return n;
}

RxEvent Reassembler::count(RxEvent e) noexcept {
  switch (e) {
    case RxEvent::kTransfer: ++counters_.transfers; break;
    case RxEvent::kNotSubscribed: ++counters_.not_subscribed; break;
    case RxEvent::kMalformed: ++counters_.malformed; break;
    case RxEvent::kUnexpected: ++counters_.unexpected; break;
    case RxEvent::kDuplicate: ++counters_.duplicates; break;
    case RxEvent::kCrcError: ++counters_.crc_errors; break;
    case RxEvent::kNoSession: ++counters_.no_session; break;
    default: break;
  }
  return e;
}

Reassembler::Session* Reassembler::find_or_make(std::uint16_t subject, std::uint8_t source, int sub,
                                                std::int64_t now, bool make) noexcept {
  Session* free_slot = nullptr;
  Session* oldest_idle = nullptr;
  for (auto& s : sessions_) {
    if (s.used) {
      if (s.subject == subject && s.source == source) return &s;
      // Reusable once nothing of it matters any more: no transfer in progress within the
      // timeout, and its duplicate window has passed.
      if (now - s.last_us > config_.transfer_id_timeout_us || now < s.last_us - config_.transfer_id_timeout_us) {
        if (oldest_idle == nullptr || s.last_us < oldest_idle->last_us) oldest_idle = &s;
      }
    } else if (free_slot == nullptr) {
      free_slot = &s;
    }
  }
  if (!make) return nullptr;  // only a start frame opens a session
  Session* s = free_slot != nullptr ? free_slot : oldest_idle;
  if (s == nullptr) return nullptr;
  std::uint8_t* buf = s->buf;
  const std::size_t cap = s->cap;
  *s = Session{};
  s->buf = buf;
  s->cap = cap;
  s->used = true;
  s->subject = subject;
  s->source = source;
  s->sub = sub;
  s->last_us = now;
  return s;
}

RxEvent Reassembler::accept(const CanFrame& f, Transfer* out) noexcept {
  if (!configured_) return RxEvent::kNotConfigured;
  ++counters_.frames;
  if (!f.extended) return count(RxEvent::kMalformed);
  if (!valid_data_length(f.len, f.fd) || f.len == 0) return count(RxEvent::kMalformed);
  MessageId id;
  const IdError ie = unpack_message_id(f.id, &id);
  if (ie == IdError::kService) return count(RxEvent::kNotSubscribed);
  if (ie != IdError::kNone) return count(RxEvent::kMalformed);

  const std::uint8_t tail = f.data[f.len - 1];
  const bool start = (tail & kTailStart) != 0;
  const bool end = (tail & kTailEnd) != 0;
  const bool toggle = (tail & kTailToggle) != 0;
  const std::uint8_t tid = tail & 31u;
  const std::size_t n = static_cast<std::size_t>(f.len) - 1;  // payload bytes in this frame
  if (start && !toggle) return count(RxEvent::kMalformed);   // v0 frame or corrupted
  if (id.anonymous && !(start && end)) return count(RxEvent::kMalformed);
  if (!end && n < static_cast<std::size_t>(kMtuClassic - 1)) return count(RxEvent::kMalformed);
  if (n == 0 && !(start && end)) return count(RxEvent::kMalformed);

  int sub = -1;
  for (std::size_t i = 0; i < config_.subscriptions.size(); ++i) {
    if (config_.subscriptions[i].subject_id == id.subject_id) {
      sub = static_cast<int>(i);
      break;
    }
  }
  if (sub < 0) return count(RxEvent::kNotSubscribed);
  const std::size_t extent = config_.subscriptions[static_cast<std::size_t>(sub)].extent_bytes;
  const std::int64_t now = f.timestamp_us;
  const std::int64_t timeout = config_.transfer_id_timeout_us;

  if (id.anonymous) {  // no session: anonymous nodes have no state
    out->id = id;
    out->transfer_id = tid;
    out->timestamp_us = now;
    out->frame_count = 1;
    // Anonymous transfers have no session: the payload points into the caller's frame.
    out->payload = f.data.data();
    out->size = n < extent ? n : extent;
    return count(RxEvent::kTransfer);
  }

  Session* s = find_or_make(id.subject_id, id.source_node_id, sub, now, start);
  if (s == nullptr) return count(start ? RxEvent::kNoSession : RxEvent::kUnexpected);
  const bool within = [&](std::int64_t t0) { return now >= t0 && now - t0 <= timeout; }(s->done_us);

  if (start) {
    if (s->has_done && s->done_tid == tid && within) {
      s->last_us = now;
      return count(RxEvent::kDuplicate);
    }
    if (s->active && s->tid == tid && s->frames == 1 && now - s->start_us <= timeout && now >= s->start_us) {
      return count(RxEvent::kDuplicate);  // the start frame again
    }
    s->active = false;
    if (end) {  // single-frame transfer
      const std::size_t keep = n < extent ? n : extent;
      std::memcpy(s->buf, f.data.data(), keep);
      s->has_done = true;
      s->done_tid = tid;
      s->done_us = now;
      s->last_us = now;
      out->id = id;
      out->transfer_id = tid;
      out->timestamp_us = now;
      out->frame_count = 1;
      out->payload = s->buf;
      out->size = keep;
      return count(RxEvent::kTransfer);
    }
    s->active = true;
    s->tid = tid;
    s->toggle = false;  // next frame
    s->frames = 1;
    s->frame_len = f.len;
    s->priority = id.priority;
    s->start_us = now;
    s->last_us = now;
    s->crc = crc16_add(kCrcInitial, f.data.data(), n);
    const std::size_t keep = n < s->cap ? n : s->cap;
    std::memcpy(s->buf, f.data.data(), keep);
    s->total = n;
    return count(RxEvent::kIncomplete);
  }

  // Continuation frame.
  if (!s->active || s->tid != tid || s->priority != id.priority) return count(RxEvent::kUnexpected);
  if (now < s->start_us || now - s->start_us > timeout) {
    s->active = false;
    return count(RxEvent::kUnexpected);
  }
  if (toggle != s->toggle) return count(RxEvent::kUnexpected);  // repeated frame or a lost one
  if (!end && f.len != s->frame_len) return count(RxEvent::kMalformed);
  if (end && f.len > s->frame_len) return count(RxEvent::kMalformed);
  s->crc = crc16_add(s->crc, f.data.data(), n);
  if (s->total < s->cap) {
    const std::size_t room = s->cap - s->total;
    std::memcpy(s->buf + s->total, f.data.data(), n < room ? n : room);
  }
  s->total += n;
  s->frames = static_cast<std::uint16_t>(s->frames + 1);
  s->toggle = !s->toggle;
  s->last_us = now;
  if (!end) {
    if (s->frames == 0xFFFF) {
      s->active = false;
      return count(RxEvent::kMalformed);
    }
    return count(RxEvent::kIncomplete);
  }
  s->active = false;
  if (s->crc != 0 || s->total < 2) return count(RxEvent::kCrcError);
  s->has_done = true;
  s->done_tid = tid;
  s->done_us = s->start_us;
  const std::size_t payload = s->total - 2;
  out->id = id;
  out->id.priority = s->priority;
  out->transfer_id = tid;
  out->timestamp_us = s->start_us;
  out->frame_count = s->frames;
  out->payload = s->buf;
  out->size = payload < extent ? payload : extent;
  return count(RxEvent::kTransfer);
}

}  // namespace apace::cyphal

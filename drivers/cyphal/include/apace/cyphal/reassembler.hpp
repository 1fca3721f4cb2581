#pragma once
// Reception side of Cyphal/CAN: frames in, complete message transfers out.
// Fixed capacity: configure() allocates one session table (per source node and subject) and one
// payload buffer per session; accept() never allocates, never blocks and never throws.
//
// Rules (Specification 4.2.2 and 4.2.3, implemented here without a library):
//  - a frame whose ID or tail byte is invalid is malformed: reserved bit 23 or 7 set, a start
//    frame with toggle 0, an anonymous multi-frame transfer, an empty frame, a non-last frame
//    with fewer than 7 payload bytes or of another length than the first frame;
//  - a start frame opens a transfer; later frames must carry the same transfer-ID and the
//    alternating toggle, else they are dropped as unexpected (a repeated frame has the toggle of
//    its predecessor, so duplicates are dropped by this rule);
//  - a transfer whose first frame is older than the transfer-ID timeout is abandoned;
//  - a transfer with the transfer-ID of the last one completed from the same source and subject
//    within the transfer-ID timeout is a duplicate;
//  - a multi-frame transfer is accepted only if the CRC over payload, padding and CRC is 0;
//  - payload beyond the subscription's extent is truncated (implicit truncation rule), the CRC
//    is still checked over everything received.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "apace/core/error.hpp"
#include "apace/cyphal/can_frame.hpp"
#include "apace/cyphal/can_id.hpp"

namespace apace::cyphal {

struct Subscription {
  std::uint16_t subject_id = 0;
  std::uint16_t extent_bytes = 64;  // largest payload kept; more is truncated
};

struct ReassemblerConfig {
  std::vector<Subscription> subscriptions;
  int max_sessions = 32;                         // (source, subject) pairs tracked at once
  std::int64_t transfer_id_timeout_us = 2'000'000;  // Cyphal's recommended default
};

enum class RxEvent : std::uint8_t {
  kIncomplete = 0,   // frame taken, transfer not complete yet
  kTransfer,         // *out holds a complete transfer
  kNotSubscribed,    // valid frame of a subject we do not listen to (or a service frame)
  kMalformed,        // invalid ID or tail byte (see rules above)
  kUnexpected,       // no matching transfer in progress, wrong transfer-ID or toggle
  kDuplicate,        // transfer already received
  kCrcError,         // multi-frame transfer with a wrong CRC
  kNoSession,        // session table full (and no session idle long enough to reuse)
  kNotConfigured,
};
const char* rx_event_name(RxEvent e) noexcept;

struct Transfer {
  MessageId id;
  std::uint8_t transfer_id = 0;
  std::int64_t timestamp_us = 0;  // first frame
  std::uint16_t frame_count = 0;
  // Valid until the next accept() (anonymous transfers: points into the frame passed in).
  const std::uint8_t* payload = nullptr;
  std::size_t size = 0;                   // payload bytes (CAN FD padding included, CRC not)
};

struct RxCounters {
  std::uint64_t frames = 0, transfers = 0, not_subscribed = 0, malformed = 0, unexpected = 0,
                duplicates = 0, crc_errors = 0, no_session = 0;
};

class Reassembler {
 public:
  Status configure(const ReassemblerConfig& config);
  RxEvent accept(const CanFrame& frame, Transfer* out) noexcept;
  const RxCounters& counters() const noexcept { return counters_; }
  std::size_t active_sessions() const noexcept;
  std::size_t buffer_bytes() const noexcept { return storage_.size(); }

 private:
  struct Session {
    bool used = false;
    bool active = false;     // a multi-frame transfer in progress
    bool toggle = true;      // expected toggle of the next frame
    bool has_done = false;   // a transfer was completed (for duplicate detection)
    std::uint8_t source = 0;
    std::uint8_t priority = 0;
    std::uint8_t tid = 0;
    std::uint8_t done_tid = 0;
    std::uint8_t frame_len = 0;  // data length of the first frame
    std::uint16_t subject = 0;
    std::uint16_t frames = 0;
    std::uint16_t crc = 0;
    int sub = 0;             // subscription index
    std::int64_t start_us = 0;
    std::int64_t last_us = 0;
    std::int64_t done_us = 0;
    std::size_t total = 0;   // bytes received incl. CRC
    std::uint8_t* buf = nullptr;
    std::size_t cap = 0;
  };
  Session* find_or_make(std::uint16_t subject, std::uint8_t source, int sub, std::int64_t now, bool make) noexcept;
  RxEvent count(RxEvent e) noexcept;

  ReassemblerConfig config_;
  std::vector<Session> sessions_;
  std::vector<std::uint8_t> storage_;
  RxCounters counters_;
  bool configured_ = false;
};

}  // namespace apace::cyphal

#include "apace/cyphal/can_id.hpp"

#include "apace/cyphal/can_frame.hpp"

namespace apace::cyphal {
namespace {
constexpr std::uint32_t kService = 1u << 25;
constexpr std::uint32_t kAnonymous = 1u << 24;
constexpr std::uint32_t kReserved23 = 1u << 23;
constexpr std::uint32_t kReserved22_21 = 3u << 21;
constexpr std::uint32_t kReserved7 = 1u << 7;
}  // namespace

const char* id_error_text(IdError e) noexcept {
  switch (e) {
    case IdError::kNone: return "ok";
    case IdError::kNotExtended: return "not a 29-bit frame";
    case IdError::kService: return "service frame";
    case IdError::kReserved23: return "reserved bit 23 set";
    case IdError::kReserved7: return "reserved bit 7 set";
    case IdError::kOutOfRange: return "field out of range";
  }
  return "unknown";
}

std::uint8_t round_up_fd_length(std::uint8_t n) noexcept {
  if (n <= 8) return n;
  if (n <= 24) return static_cast<std::uint8_t>((n + 3) / 4 * 4);
  if (n <= 32) return 32;
  if (n <= 48) return 48;
  return 64;
}

bool valid_data_length(std::uint8_t n, bool fd) noexcept {
  if (!fd) return n <= 8;
  return n <= 64 && round_up_fd_length(n) == n;
}

IdError pack_message_id(const MessageId& m, std::uint32_t* out) noexcept {
  if (m.priority > kPriorityMax || m.subject_id > kSubjectIdMax || m.source_node_id > kNodeIdMax) {
    return IdError::kOutOfRange;
  }
  std::uint32_t id = (static_cast<std::uint32_t>(m.priority) << 26) | kReserved22_21 |
                     (static_cast<std::uint32_t>(m.subject_id) << 8) | m.source_node_id;
  if (m.anonymous) id |= kAnonymous;
  *out = id;
  return IdError::kNone;
}

IdError unpack_message_id(std::uint32_t can_id, MessageId* out) noexcept {
  if (can_id > kCanExtIdMask) return IdError::kOutOfRange;
  if (can_id & kService) return IdError::kService;
  if (can_id & kReserved23) return IdError::kReserved23;
  if (can_id & kReserved7) return IdError::kReserved7;
  out->priority = static_cast<std::uint8_t>((can_id >> 26) & 7u);
  out->anonymous = (can_id & kAnonymous) != 0;
  out->subject_id = static_cast<std::uint16_t>((can_id >> 8) & kSubjectIdMax);
  out->source_node_id = static_cast<std::uint8_t>(can_id & kNodeIdMax);
  return IdError::kNone;
}

}  // namespace apace::cyphal

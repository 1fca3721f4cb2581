#pragma once
// Cyphal/CAN v1.0 29-bit CAN ID of message frames (Specification 4.2.1):
//   bits 28..26 priority (0 exceptional .. 7 optional), bit 25 service-not-message = 0,
//   bit 24 anonymous, bit 23 reserved = 0, bits 22..21 reserved, transmitted as 1 and
//   ignored on reception, bits 20..8 subject-ID (13 bits), bit 7 reserved = 0,
//   bits 6..0 source node-ID.
// Service frames (bit 25 = 1) are recognised and reported as not handled here.
#include <cstdint>

namespace apace::cyphal {

inline constexpr std::uint16_t kSubjectIdMax = 8191;
inline constexpr std::uint8_t kNodeIdMax = 127;
inline constexpr std::uint8_t kPriorityMax = 7;

struct MessageId {
  std::uint8_t priority = 4;        // 4 = nominal
  std::uint16_t subject_id = 0;     // 0..8191
  std::uint8_t source_node_id = 0;  // 0..127 (pseudo-ID when anonymous)
  bool anonymous = false;
};

enum class IdError : std::uint8_t {
  kNone = 0,
  kNotExtended,      // 11-bit frame: not Cyphal/CAN v1.0
  kService,          // service transfer (not handled by this node)
  kReserved23,       // bit 23 set
  kReserved7,        // bit 7 set in a message frame
  kOutOfRange,       // a field too large for its bits, or ID above 29 bits
};
const char* id_error_text(IdError e) noexcept;

// Packs a message CAN ID; kOutOfRange when a field does not fit.
IdError pack_message_id(const MessageId& m, std::uint32_t* out) noexcept;
// Parses a 29-bit message CAN ID.
IdError unpack_message_id(std::uint32_t can_id, MessageId* out) noexcept;

}  // namespace apace::cyphal

#pragma once
// Transmission side of Cyphal/CAN: a message transfer as one or more frames.
// Tail byte (last data byte of every frame): bit 7 start-of-transfer, bit 6 end-of-transfer,
// bit 5 toggle (1 in the first frame, alternating), bits 4..0 transfer-ID (modulo 32).
// Single-frame: payload, zero padding up to the next valid FD length, tail; no CRC.
// Multi-frame: every frame but the last carries MTU-1 payload bytes; the payload is followed
// by the CRC-16/CCITT-FALSE of payload and padding, big-endian; zero padding goes only into
// the last frame, before the CRC, so that the last frame has a valid FD length.
#include <cstddef>
#include <cstdint>

#include "apace/cyphal/can_frame.hpp"
#include "apace/cyphal/can_id.hpp"

namespace apace::cyphal {

inline constexpr std::uint8_t kTransferIdModulo = 32;
inline constexpr std::uint8_t kTailStart = 0x80;
inline constexpr std::uint8_t kTailEnd = 0x40;
inline constexpr std::uint8_t kTailToggle = 0x20;

inline std::uint8_t make_tail(bool start, bool end, bool toggle, std::uint8_t transfer_id) noexcept {
  return static_cast<std::uint8_t>((start ? kTailStart : 0) | (end ? kTailEnd : 0) |
                                   (toggle ? kTailToggle : 0) | (transfer_id & 31u));
}

// Frames needed for a payload of `size` bytes at MTU `mtu` (8 or 64).
std::size_t frames_needed(std::size_t size, int mtu) noexcept;

// Writes the frames of one transfer into out[0..max_frames). Returns the frame count, or 0 when
// the ID is invalid, the MTU is not 8 or 64, the transfer does not fit into max_frames, or an
// anonymous transfer would need more than one frame. Never allocates.
std::size_t encode_transfer(const MessageId& id, std::uint8_t transfer_id, const std::uint8_t* payload,
                            std::size_t size, int mtu, CanFrame* out, std::size_t max_frames) noexcept;

}  // namespace apace::cyphal

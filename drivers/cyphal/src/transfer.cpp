#include "apace/cyphal/transfer.hpp"

#include <cstring>

#include "apace/cyphal/crc.hpp"

namespace apace::cyphal {

std::size_t frames_needed(std::size_t size, int mtu) noexcept {
  const std::size_t per = static_cast<std::size_t>(mtu) - 1;
  if (size <= per) return 1;
  return (size + 2 + per - 1) / per;
}

std::size_t encode_transfer(const MessageId& id, std::uint8_t transfer_id, const std::uint8_t* payload,
                            std::size_t size, int mtu, CanFrame* out, std::size_t max_frames) noexcept {
  if (mtu != kMtuClassic && mtu != kMtuFd) return 0;
  std::uint32_t can_id = 0;
  if (pack_message_id(id, &can_id) != IdError::kNone) return 0;
  const bool fd = mtu == kMtuFd;
  const std::size_t per = static_cast<std::size_t>(mtu) - 1;  // payload bytes per frame
  const std::uint8_t tid = transfer_id & 31u;
  if (size <= per) {  // single frame: payload, padding, tail
    if (max_frames < 1) return 0;
    CanFrame& f = out[0];
    f = CanFrame{};
    f.id = can_id;
    f.fd = fd;
    const auto n = static_cast<std::uint8_t>(size + 1);
    f.len = fd ? round_up_fd_length(n) : n;
    if (size > 0) std::memcpy(f.data.data(), payload, size);
    f.data[f.len - 1] = make_tail(true, true, true, tid);
    return 1;
  }
  if (id.anonymous) return 0;
  const std::size_t count = frames_needed(size, mtu);
  if (count > max_frames) return 0;
  // The last frame holds the rest of payload and CRC (the CRC may straddle two frames) and the
  // tail; zero padding before the CRC rounds it up to a valid CAN FD length.
  const std::size_t rest = size + 2 - (count - 1) * per;  // 1..per bytes before the tail
  const std::size_t raw = rest + 1;
  const std::size_t last_len = fd ? round_up_fd_length(static_cast<std::uint8_t>(raw)) : raw;
  const std::size_t padding = last_len - raw;
  std::uint16_t crc = crc16_add(kCrcInitial, payload, size);
  static constexpr std::uint8_t kZeros[64] = {};
  crc = crc16_add(crc, kZeros, padding);
  // Logical stream: payload, padding, crc_hi, crc_lo; split into chunks of `per`.
  const std::size_t stream = size + padding + 2;
  std::size_t off = 0;
  bool toggle = true;
  for (std::size_t k = 0; k < count; ++k) {
    CanFrame& f = out[k];
    f = CanFrame{};
    f.id = can_id;
    f.fd = fd;
    const std::size_t chunk = (k + 1 < count) ? per : stream - off;
    for (std::size_t i = 0; i < chunk; ++i, ++off) {
      std::uint8_t b;
      if (off < size) b = payload[off];
      else if (off < size + padding) b = 0;
      else if (off == size + padding) b = static_cast<std::uint8_t>(crc >> 8);
      else b = static_cast<std::uint8_t>(crc & 0xFFu);
      f.data[i] = b;
    }
    f.len = static_cast<std::uint8_t>(chunk + 1);
    f.data[chunk] = make_tail(k == 0, k + 1 == count, toggle, tid);
    toggle = !toggle;
  }
  return count;
}

}  // namespace apace::cyphal

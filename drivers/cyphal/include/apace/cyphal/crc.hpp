#pragma once
// Cyphal transfer CRC: CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no xor-out).
// Check value for "123456789" is 0x29B1; appending the CRC big-endian leaves a residue of 0.
#include <cstddef>
#include <cstdint>

namespace apace::cyphal {

inline constexpr std::uint16_t kCrcInitial = 0xFFFF;

std::uint16_t crc16_add(std::uint16_t crc, const std::uint8_t* data, std::size_t size) noexcept;
inline std::uint16_t crc16(const std::uint8_t* data, std::size_t size) noexcept {
  return crc16_add(kCrcInitial, data, size);
}

}  // namespace apace::cyphal

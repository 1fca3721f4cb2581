#pragma once
// One CAN (classic or FD) data frame as the protocol sees it: 29-bit extended ID, 0..64 data
// bytes (FD lengths 0-8, 12, 16, 20, 24, 32, 48, 64), receive timestamp.
#include <array>
#include <cstdint>

namespace apace::cyphal {

inline constexpr std::uint32_t kCanExtIdMask = (1u << 29) - 1u;
inline constexpr int kMtuClassic = 8;
inline constexpr int kMtuFd = 64;

struct CanFrame {
  std::uint32_t id = 0;         // 29-bit extended ID (or 11-bit when !extended)
  bool extended = true;
  bool fd = true;               // CAN FD frame (up to 64 bytes)
  bool brs = false;             // FD bit-rate switch flag (kept through logs)
  bool esi = false;             // FD error-state indicator flag
  std::uint8_t len = 0;         // data length in bytes
  std::array<std::uint8_t, 64> data{};
  std::int64_t timestamp_us = 0;  // receive time (monotonic or log time)
};

// The smallest valid CAN FD data length >= n (n <= 64), e.g. 9 -> 12, 33 -> 48.
std::uint8_t round_up_fd_length(std::uint8_t n) noexcept;
// True when n is a valid data length: 0..8 for classic, the FD table for fd.
bool valid_data_length(std::uint8_t n, bool fd) noexcept;

}  // namespace apace::cyphal

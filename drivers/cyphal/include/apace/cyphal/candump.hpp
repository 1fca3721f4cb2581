#pragma once
// candump -l log lines (can-utils): "(SECONDS.MICROS) IFACE FRAME" with FRAME
//   classic:  ID#DATA           e.g. 1A0B0C7D#011223
//   CAN FD:   ID##FDATA         e.g. 1A0B0C7D##0112233 (flags 0, data 11 22 33)
//             F = one hex digit of FD flags (1 BRS, 2 ESI), then the data
// ID is 3 hex digits (standard) or 8 (extended); DATA is hex byte pairs (no separators).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "apace/cyphal/can_frame.hpp"

namespace apace::cyphal {

struct CandumpRecord {
  CanFrame frame;
  char iface[17] = {};
};

// Parses one line (without newline). On failure returns false and points *why at a static text.
bool parse_candump_line(std::string_view line, CandumpRecord* out, const char** why) noexcept;
// Formats one line without newline into buf; returns its length (0 if cap is too small).
std::size_t format_candump_line(const CanFrame& f, std::string_view iface, char* buf, std::size_t cap) noexcept;

}  // namespace apace::cyphal

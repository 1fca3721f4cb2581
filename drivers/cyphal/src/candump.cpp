#include "apace/cyphal/candump.hpp"

#include <cstdio>

namespace apace::cyphal {
namespace {

int hex(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

}  // namespace

bool parse_candump_line(std::string_view line, CandumpRecord* out, const char** why) noexcept {
  *out = CandumpRecord{};
  std::size_t i = 0;
  if (line.empty() || line[0] != '(') { *why = "line does not start with '(' timestamp"; return false; }
  ++i;
  std::int64_t sec = 0;
  std::size_t digits = 0;
  while (i < line.size() && line[i] >= '0' && line[i] <= '9') {
    if (++digits > 12) { *why = "timestamp seconds too long"; return false; }
    sec = sec * 10 + (line[i] - '0');
    ++i;
  }
  if (digits == 0 || i >= line.size() || line[i] != '.') { *why = "timestamp is not SECONDS.MICROS"; return false; }
  ++i;
  std::int64_t usec = 0;
  digits = 0;
  while (i < line.size() && line[i] >= '0' && line[i] <= '9') {
    usec = usec * 10 + (line[i] - '0');
    ++i;
    ++digits;
  }
  if (digits != 6 || i >= line.size() || line[i] != ')') { *why = "timestamp needs 6 fractional digits and ')'"; return false; }
  ++i;
  out->frame.timestamp_us = sec * 1'000'000 + usec;
  if (i >= line.size() || line[i] != ' ') { *why = "missing space after timestamp"; return false; }
  ++i;
  std::size_t k = 0;
  while (i < line.size() && line[i] != ' ') {
    if (k + 1 >= sizeof(out->iface)) { *why = "interface name too long"; return false; }
    out->iface[k++] = line[i++];
  }
  if (k == 0 || i >= line.size()) { *why = "missing interface or frame"; return false; }
  ++i;
  const std::size_t id_begin = i;
  std::uint32_t id = 0;
  while (i < line.size() && line[i] != '#') {
    const int h = hex(line[i]);
    if (h < 0) { *why = "CAN ID is not hexadecimal"; return false; }
    id = (id << 4) | static_cast<std::uint32_t>(h);
    ++i;
    if (i - id_begin > 8) { *why = "CAN ID longer than 8 hex digits"; return false; }
  }
  const std::size_t id_len = i - id_begin;
  if (i >= line.size()) { *why = "missing '#' after CAN ID"; return false; }
  if (id_len == 3) {
    out->frame.extended = false;
    if (id > 0x7FF) { *why = "standard CAN ID above 0x7FF"; return false; }
  } else if (id_len == 8) {
    out->frame.extended = true;
    if (id > kCanExtIdMask) { *why = "extended CAN ID has flags above bit 28 (error or RTR frame)"; return false; }
  } else {
    *why = "CAN ID must have 3 or 8 hex digits";
    return false;
  }
  out->frame.id = id;
  ++i;  // '#'
  out->frame.fd = false;
  if (i < line.size() && line[i] == '#') {
    out->frame.fd = true;
    ++i;
    if (i >= line.size()) { *why = "CAN FD frame without flags digit"; return false; }
    const int fl = hex(line[i]);
    if (fl < 0 || fl > 3) { *why = "CAN FD flags digit must be 0..3"; return false; }
    out->frame.brs = (fl & 1) != 0;
    out->frame.esi = (fl & 2) != 0;
    ++i;
  } else if (i < line.size() && (line[i] == 'R' || line[i] == 'r')) {
    *why = "remote frame (not Cyphal)";
    return false;
  }
  std::size_t n = 0;
  while (i < line.size()) {
    if (line[i] == '.') { ++i; continue; }  // candump -L optional separators
    if (i + 1 >= line.size()) { *why = "odd number of data hex digits"; return false; }
    const int hi = hex(line[i]);
    const int lo = hex(line[i + 1]);
    if (hi < 0 || lo < 0) { *why = "data is not hexadecimal"; return false; }
    const std::size_t cap = out->frame.fd ? 64 : 8;
    if (n >= cap) { *why = out->frame.fd ? "more than 64 data bytes" : "more than 8 data bytes in a classic frame"; return false; }
    out->frame.data[n++] = static_cast<std::uint8_t>(hi * 16 + lo);
    i += 2;
  }
  out->frame.len = static_cast<std::uint8_t>(n);
  if (!valid_data_length(out->frame.len, out->frame.fd)) { *why = "CAN FD data length not in {0..8,12,16,20,24,32,48,64}"; return false; }
  return true;
}

std::size_t format_candump_line(const CanFrame& f, std::string_view iface, char* buf, std::size_t cap) noexcept {
  const std::size_t need = 24 + iface.size() + 12 + 2 * static_cast<std::size_t>(f.len) + 1;
  if (cap < need || f.len > 64) return 0;
  const std::int64_t ts = f.timestamp_us < 0 ? 0 : f.timestamp_us;
  int n = std::snprintf(buf, cap, "(%lld.%06lld) %.*s ", static_cast<long long>(ts / 1'000'000),
                        static_cast<long long>(ts % 1'000'000), static_cast<int>(iface.size()), iface.data());
  if (n < 0) return 0;
  std::size_t p = static_cast<std::size_t>(n);
  n = f.extended ? std::snprintf(buf + p, cap - p, "%08X", f.id & kCanExtIdMask)
                 : std::snprintf(buf + p, cap - p, "%03X", f.id & 0x7FFu);
  if (n < 0) return 0;
  p += static_cast<std::size_t>(n);
  buf[p++] = '#';
  if (f.fd) {
    buf[p++] = '#';
    buf[p++] = "0123"[(f.brs ? 1 : 0) | (f.esi ? 2 : 0)];
  }
  static constexpr char kHex[] = "0123456789ABCDEF";
  for (std::size_t k = 0; k < f.len; ++k) {
    buf[p++] = kHex[f.data[k] >> 4];
    buf[p++] = kHex[f.data[k] & 15];
  }
  buf[p] = '\0';
  return p;
}

}  // namespace apace::cyphal

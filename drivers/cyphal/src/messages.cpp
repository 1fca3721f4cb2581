#include "apace/cyphal/messages.hpp"

#include <cstring>

namespace apace::cyphal {
namespace {

void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put_u64(std::uint8_t* p, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint32_t get_u32(const std::uint8_t* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return v;
}
std::uint64_t get_u64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(p[i]) << (8 * i);
  return v;
}
void put_f32(std::uint8_t* p, float f) {  // IEEE 754 binary32, little-endian
  std::uint32_t u;
  std::memcpy(&u, &f, 4);
  put_u32(p, u);
}
float get_f32(const std::uint8_t* p) {
  const std::uint32_t u = get_u32(p);
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

}  // namespace

const char* health_name(Health h) noexcept {
  switch (h) {
    case Health::kNominal: return "nominal";
    case Health::kAdvisory: return "advisory";
    case Health::kCaution: return "caution";
    case Health::kWarning: return "warning";
  }
  return "unknown";
}

const char* mode_name(Mode m) noexcept {
  switch (m) {
    case Mode::kOperational: return "operational";
    case Mode::kInitialization: return "initialization";
    case Mode::kMaintenance: return "maintenance";
    case Mode::kSoftwareUpdate: return "software_update";
  }
  return "reserved";
}

std::size_t serialize(const TimeSync& m, std::uint8_t* out, std::size_t cap) noexcept {
  if (cap < kTimeSyncSize) return 0;
  for (int i = 0; i < 7; ++i) out[i] = static_cast<std::uint8_t>(m.previous_transmission_timestamp_us >> (8 * i));
  return kTimeSyncSize;
}

bool deserialize(const std::uint8_t* in, std::size_t size, TimeSync* out) noexcept {
  if (size < kTimeSyncSize) return false;
  std::uint64_t v = 0;
  for (int i = 0; i < 7; ++i) v |= static_cast<std::uint64_t>(in[i]) << (8 * i);
  out->previous_transmission_timestamp_us = v;
  return true;
}

std::size_t serialize(const Heartbeat& m, std::uint8_t* out, std::size_t cap) noexcept {
  if (cap < kHeartbeatSize) return 0;
  put_u32(out, m.uptime_s);
  out[4] = static_cast<std::uint8_t>(static_cast<unsigned>(m.health) & 3u);
  out[5] = static_cast<std::uint8_t>(static_cast<unsigned>(m.mode) & 7u);
  out[6] = m.vendor_specific_status_code;
  return kHeartbeatSize;
}

bool deserialize(const std::uint8_t* in, std::size_t size, Heartbeat* out) noexcept {
  if (size < kHeartbeatSize) return false;
  out->uptime_s = get_u32(in);
  out->health = static_cast<Health>(in[4] & 3u);
  out->mode = static_cast<Mode>(in[5] & 7u);  // values 4..7 are reserved; kept as they are
  out->vendor_specific_status_code = in[6];
  return true;
}

std::size_t serialize(const SetpointNed& m, std::uint8_t* out, std::size_t cap) noexcept {
  if (cap < kSetpointSize) return 0;
  put_u64(out, m.timestamp_us);
  for (int i = 0; i < 3; ++i) put_f32(out + 8 + 4 * i, m.position_ned_m[static_cast<std::size_t>(i)]);
  for (int i = 0; i < 3; ++i) put_f32(out + 20 + 4 * i, m.velocity_ned_mps[static_cast<std::size_t>(i)]);
  for (int i = 0; i < 3; ++i) put_f32(out + 32 + 4 * i, m.acceleration_ned_mps2[static_cast<std::size_t>(i)]);
  put_f32(out + 44, m.yaw_ned_rad);
  put_f32(out + 48, m.yaw_rate_ned_radps);
  put_u32(out + 52, m.sequence);
  return kSetpointSize;
}

bool deserialize(const std::uint8_t* in, std::size_t size, SetpointNed* out) noexcept {
  if (size < kSetpointSize) return false;
  out->timestamp_us = get_u64(in);
  for (int i = 0; i < 3; ++i) out->position_ned_m[static_cast<std::size_t>(i)] = get_f32(in + 8 + 4 * i);
  for (int i = 0; i < 3; ++i) out->velocity_ned_mps[static_cast<std::size_t>(i)] = get_f32(in + 20 + 4 * i);
  for (int i = 0; i < 3; ++i) out->acceleration_ned_mps2[static_cast<std::size_t>(i)] = get_f32(in + 32 + 4 * i);
  out->yaw_ned_rad = get_f32(in + 44);
  out->yaw_rate_ned_radps = get_f32(in + 48);
  out->sequence = get_u32(in + 52);
  return true;
}

}  // namespace apace::cyphal

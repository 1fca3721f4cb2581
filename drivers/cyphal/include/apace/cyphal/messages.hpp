#pragma once
// Message payloads carried over Cyphal (little-endian, DSDL bit order: least significant first;
// nested composite types aligned to bytes).
//  - uavcan.node.Heartbeat.1.0 on fixed subject 7509, 7 bytes: uint32 uptime [s] (bytes 0-3),
//    uavcan.node.Health.1.0 (uint2, byte 4), uavcan.node.Mode.1.0 (uint3, byte 5),
//    uint8 vendor_specific_status_code (byte 6). Published at least once per second; a node
//    not heard for 3 s (OFFLINE_TIMEOUT) is offline.
//  - uavcan.time.Synchronization.1.0 on fixed subject 7168, 7 bytes: truncated uint56
//    previous_transmission_timestamp_microsecond (the master's time of its PREVIOUS
//    publication, 0 if none within a second), published at >= 1 Hz by the time master.
//  - apace.SetpointNed (our own fixed layout, 56 bytes, table in drivers/README.md) on a
//    configurable subject.
// Decoding requires the full size; a shorter payload is malformed (CAN FD padding after the
// fixed fields is ignored).
#include <array>
#include <cstddef>
#include <cstdint>

namespace apace::cyphal {

inline constexpr std::uint16_t kHeartbeatSubjectId = 7509;
inline constexpr std::size_t kHeartbeatSize = 7;
inline constexpr std::uint16_t kTimeSyncSubjectId = 7168;
inline constexpr std::size_t kTimeSyncSize = 7;
inline constexpr std::uint16_t kDefaultSetpointSubjectId = 1200;
inline constexpr std::size_t kSetpointSize = 56;

enum class Health : std::uint8_t { kNominal = 0, kAdvisory = 1, kCaution = 2, kWarning = 3 };
enum class Mode : std::uint8_t { kOperational = 0, kInitialization = 1, kMaintenance = 2, kSoftwareUpdate = 3 };
const char* health_name(Health h) noexcept;
const char* mode_name(Mode m) noexcept;

struct Heartbeat {
  std::uint32_t uptime_s = 0;
  Health health = Health::kNominal;
  Mode mode = Mode::kOperational;
  std::uint8_t vendor_specific_status_code = 0;
};

// Setpoint in the autopilot's frame (NED world); `timestamp_us` is in the autopilot's clock.
struct SetpointNed {
  std::uint64_t timestamp_us = 0;
  std::array<float, 3> position_ned_m{};
  std::array<float, 3> velocity_ned_mps{};
  std::array<float, 3> acceleration_ned_mps2{};
  float yaw_ned_rad = 0.0f;      // heading, from north towards east
  float yaw_rate_ned_radps = 0.0f;
  std::uint32_t sequence = 0;
};

struct TimeSync {
  std::uint64_t previous_transmission_timestamp_us = 0;  // 56 bits on the wire
};

std::size_t serialize(const TimeSync& m, std::uint8_t* out, std::size_t cap) noexcept;
bool deserialize(const std::uint8_t* in, std::size_t size, TimeSync* out) noexcept;
std::size_t serialize(const Heartbeat& m, std::uint8_t* out, std::size_t cap) noexcept;  // bytes or 0
bool deserialize(const std::uint8_t* in, std::size_t size, Heartbeat* out) noexcept;
std::size_t serialize(const SetpointNed& m, std::uint8_t* out, std::size_t cap) noexcept;
bool deserialize(const std::uint8_t* in, std::size_t size, SetpointNed* out) noexcept;

}  // namespace apace::cyphal

#pragma once
// The topics a log can hold (every rt/apace topic of rt/README.md) with their DDS type, QoS
// profile and ros2msg schema, and CDR (de)serialization through Cyclone's own CDR stream code
// (the bytes ROS 2 puts in an MCAP message: the 4-byte encapsulation header CDR_LE 00 01 00 00,
// then the XCDR1 body).
#include <dds/dds.h>
#include <dds/ddsi/ddsi_cdrstream.h>

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "apace/core/error.hpp"
#include "apace/rt/qos.hpp"

namespace apace::hil {

struct LogTopic {
  std::string_view topic;  // rt/apace/vio/odometry
  std::string_view type;   // Odometry (the .msg name)
  const dds_topic_descriptor_t* descriptor = nullptr;
  rt::QosProfile qos = rt::QosProfile::kSensorData;
  std::string schema_name() const { return "apace_msgs/msg/" + std::string(type); }
  std::uint32_t sample_size() const noexcept { return descriptor->m_size; }
};

std::span<const LogTopic> log_topics() noexcept;
const LogTopic* find_log_topic(std::string_view topic) noexcept;
const LogTopic* find_log_type(std::string_view schema_name) noexcept;  // apace_msgs/msg/Odometry
// The generated ros2msg text of a topic's type (empty if the generator did not emit it).
std::string_view ros2_schema_text(const LogTopic& t) noexcept;

inline constexpr std::uint8_t kCdrLeHeader[4] = {0x00, 0x01, 0x00, 0x00};

// Reusable serializer: after the first sample of a size it does not allocate.
class CdrWriter {
 public:
  CdrWriter();
  ~CdrWriter();
  CdrWriter(const CdrWriter&) = delete;
  CdrWriter& operator=(const CdrWriter&) = delete;
  // Serializes `sample` (a generated C struct of `t`); the bytes stay valid until the next call.
  std::span<const std::uint8_t> serialize(const LogTopic& t, const void* sample) noexcept;

 private:
  dds_ostreamLE_t os_{};
  std::vector<std::uint8_t> scratch_;
};

// Checks CDR bytes against the type (Cyclone's normalize: sizes, booleans, byte order) and
// deserializes them into `sample` (t.sample_size() bytes). `scratch` is reused.
Status deserialize_cdr(const LogTopic& t, const std::uint8_t* data, std::size_t size, void* sample,
                       std::vector<std::uint8_t>& scratch);

}  // namespace apace::hil

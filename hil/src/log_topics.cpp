#include "apace/hil/log_topics.hpp"

#include <cstring>

#include "apace/hil/ros2_schemas.hpp"
#include "apace/rt/messages.hpp"

namespace apace::hil {
namespace {

constexpr std::uint32_t kXcdr1 = 1;  // kXcdr1 of Cyclone's q_protocol.h (plain CDR)

template <class T>
LogTopic entry(std::string_view type) {
  return LogTopic{rt::MessageTraits<T>::kTopic, type, rt::MessageTraits<T>::descriptor(), rt::MessageTraits<T>::kQos};
}

const std::vector<LogTopic>& table() {
  static const std::vector<LogTopic> t = {
      entry<rt::msg::CameraFrames>("CameraFrames"), entry<rt::msg::Features>("Features"),
      entry<rt::msg::Odometry>("Odometry"),         entry<rt::msg::Landmarks>("Landmarks"),
      entry<rt::msg::Imu>("Imu"),
      entry<rt::msg::Goal>("Goal"),
      entry<rt::msg::Trajectory>("Trajectory"),     entry<rt::msg::PlannerStatus>("PlannerStatus"),
      entry<rt::msg::Setpoint>("Setpoint"),         entry<rt::msg::LoopStatus>("LoopStatus"),
      entry<rt::msg::Clock>("Clock"),               entry<rt::msg::ClockAck>("ClockAck"),
      // apace-sim's true state: what estimates are scored against, and replayed with the frames.
      LogTopic{rt::kGroundTruthTopic, "Odometry", rt::MessageTraits<rt::msg::Odometry>::descriptor(),
               rt::MessageTraits<rt::msg::Odometry>::kQos},
  };
  return t;
}

}  // namespace

std::span<const LogTopic> log_topics() noexcept { return table(); }

const LogTopic* find_log_topic(std::string_view topic) noexcept {
  for (const auto& t : table())
    if (t.topic == topic) return &t;
  return nullptr;
}
const LogTopic* find_log_type(std::string_view schema_name) noexcept {
  for (const auto& t : table())
    if (t.schema_name() == schema_name) return &t;
  return nullptr;
}
std::string_view ros2_schema_text(const LogTopic& t) noexcept {
  for (const auto& s : ros2_schemas())
    if (s.type == t.type) return s.text;
  return {};
}

CdrWriter::CdrWriter() { dds_ostreamLE_init(&os_, 0, kXcdr1); }
CdrWriter::~CdrWriter() { dds_ostreamLE_fini(&os_); }

std::span<const std::uint8_t> CdrWriter::serialize(const LogTopic& t, const void* sample) noexcept {
  os_.x.m_index = 0;
  // The body aligns relative to the byte after the encapsulation header (as on the wire), and
  // Cyclone's stream aligns relative to its own start: serialize the body alone, then prefix.
  dds_stream_writeLE(&os_, static_cast<const char*>(sample), t.descriptor->m_ops);
  const std::uint32_t body = os_.x.m_index;
  if (scratch_.size() < body + 4u) scratch_.resize(body + 4u);
  std::memcpy(scratch_.data(), kCdrLeHeader, 4);
  std::memcpy(scratch_.data() + 4, os_.x.m_buffer, body);
  return {scratch_.data(), body + 4u};
}

Status deserialize_cdr(const LogTopic& t, const std::uint8_t* data, std::size_t size, void* sample,
                       std::vector<std::uint8_t>& scratch) {
  if (size < 4) return make_error(ErrorCode::kParseError, "CDR: " + std::to_string(size) + " bytes, no encapsulation header");
  const unsigned id = (unsigned{data[0]} << 8) | data[1];
  bool swap = false;
  if (id == 0x0001) {
    swap = false;  // CDR_LE
  } else if (id == 0x0000) {
    swap = true;   // CDR_BE
  } else {
    return make_error(ErrorCode::kParseError, "CDR: encapsulation 0x" + [&] {
      char b[8];
      std::snprintf(b, sizeof b, "%04x", id);
      return std::string(b);
    }() + " is not plain CDR (XCDR1)");
  }
  if (size - 4 > UINT32_MAX) return make_error(ErrorCode::kParseError, "CDR: sample too large");
  scratch.assign(data + 4, data + size);
  std::uint32_t actual = 0;
  const bool native_le = DDSRT_ENDIAN == DDSRT_LITTLE_ENDIAN;
  const std::uint32_t n = static_cast<std::uint32_t>(scratch.size());
  std::uint32_t off = 0;
  if (dds_stream_normalize_data(reinterpret_cast<char*>(scratch.data()), &off, n, native_le ? swap : !swap,
                                kXcdr1, t.descriptor->m_ops) == nullptr)
    return make_error(ErrorCode::kParseError, "CDR: " + std::to_string(size) + " bytes do not hold a valid " +
                                                  std::string(t.type));
  actual = off;
  if (actual > n || n - actual > 3)  // a writer may pad the body to a multiple of 4
    return make_error(ErrorCode::kParseError, "CDR: " + std::string(t.type) + " takes " + std::to_string(actual + 4) +
                                                  " bytes, the message has " + std::to_string(size));
  std::memset(sample, 0, t.sample_size());
  dds_istream_t is;
  dds_istream_init(&is, n, scratch.data(), kXcdr1);
  dds_stream_read(&is, static_cast<char*>(sample), t.descriptor->m_ops);
  dds_istream_fini(&is);
  return {};
}

}  // namespace apace::hil

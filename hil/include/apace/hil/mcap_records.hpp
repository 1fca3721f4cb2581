#pragma once
// MCAP (https://mcap.dev/spec, major version 0) records as this project writes and reads them:
// opcodes, the record contents we use, and the little-endian field encoding. A record is
// <opcode u8><content length u64><content>; strings and byte arrays carry a u32 length, chunk
// records a u64 length, maps and arrays a u32 byte length.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace apace::hil::mcap {

// 0x89 'M' 'C' 'A' 'P' <major version '0'> '\r' '\n', at the start and at the end of a file.
inline constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
inline constexpr std::size_t kVersionByte = 5;
inline constexpr std::size_t kRecordPrefix = 9;   // opcode + u64 length
inline constexpr std::size_t kFooterContent = 20;  // summary_start, summary_offset_start, summary_crc

enum class Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};
std::string_view opcode_name(std::uint8_t opcode) noexcept;

enum class Compression : std::uint8_t { kNone, kZstd, kLz4 };
std::string_view compression_name(Compression c) noexcept;  // "", "zstd", "lz4" as in the file
std::optional<Compression> parse_compression(std::string_view file_name) noexcept;

struct Header {
  std::string profile;  // "ros2"
  std::string library;
};

struct Schema {
  std::uint16_t id = 0;  // 0 is reserved ("no schema")
  std::string name;      // e.g. apace_msgs/msg/Odometry
  std::string encoding;  // "ros2msg"
  std::string data;      // the schema text
};

struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;
  std::string topic;
  std::string message_encoding;  // "cdr"
  std::vector<std::pair<std::string, std::string>> metadata;
};

// A message as stored; data points into the writer's caller or the reader's chunk buffer.
struct MessageView {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0;      // receive time
  std::uint64_t publish_time_ns = 0;  // source (publish) time
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
};

struct ChunkIndex {
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::uint64_t chunk_start_offset = 0;  // file offset of the chunk record's opcode
  std::uint64_t chunk_length = 0;        // whole chunk record, prefix included
  std::vector<std::pair<std::uint16_t, std::uint64_t>> message_index_offsets;  // channel -> file offset
  std::uint64_t message_index_length = 0;
  std::string compression;
  std::uint64_t compressed_size = 0;
  std::uint64_t uncompressed_size = 0;
};

struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::vector<std::pair<std::uint16_t, std::uint64_t>> channel_message_counts;
};

struct SummaryOffset {
  std::uint8_t group_opcode = 0;
  std::uint64_t group_start = 0;
  std::uint64_t group_length = 0;
};

struct Footer {
  std::uint64_t summary_start = 0;         // 0: no summary section
  std::uint64_t summary_offset_start = 0;  // 0: no summary offset section
  std::uint32_t summary_crc = 0;           // 0: not computed
};

// CRC-32 (ISO-HDLC, the one MCAP uses), continuing from `crc` (0 to start).
std::uint32_t crc32(const void* data, std::size_t size, std::uint32_t crc = 0) noexcept;

// Appends little-endian MCAP fields to a byte buffer.
class RecordWriter {
 public:
  explicit RecordWriter(std::vector<std::uint8_t>& out) : out_(out) {}
  void u8(std::uint8_t v) { out_.push_back(v); }
  void u16(std::uint16_t v) { le(v, 2); }
  void u32(std::uint32_t v) { le(v, 4); }
  void u64(std::uint64_t v) { le(v, 8); }
  void str(std::string_view s);    // u32 length + bytes
  void raw(const void* p, std::size_t n);
  // Starts a record; end_record() patches its length.
  std::size_t begin_record(Opcode op);
  void end_record(std::size_t begin);
  // u32 byte-length prefix for maps/arrays.
  std::size_t begin_u32_length();
  void end_u32_length(std::size_t begin);

 private:
  void le(std::uint64_t v, int bytes);
  std::vector<std::uint8_t>& out_;
};

// Serialized records (each appends one whole record to `out`).
void write_header(RecordWriter& w, const Header& h);
void write_schema(RecordWriter& w, const Schema& s);
void write_channel(RecordWriter& w, const Channel& c);
void write_message(RecordWriter& w, const MessageView& m);
void write_chunk_index(RecordWriter& w, const ChunkIndex& c);
void write_statistics(RecordWriter& w, const Statistics& s);
void write_summary_offset(RecordWriter& w, const SummaryOffset& s);
void write_data_end(RecordWriter& w, std::uint32_t data_crc);

// Bounds-checked little-endian reads over one record's content. Every failed read sets
// the error once (with the absolute file offset of the field) and returns zero / empty.
class FieldReader {
 public:
  FieldReader(const std::uint8_t* data, std::size_t size, std::uint64_t file_offset, std::string_view what)
      : p_(data), size_(size), base_(file_offset), what_(what) {}
  std::uint8_t u8();
  std::uint16_t u16();
  std::uint32_t u32();
  std::uint64_t u64();
  std::string str();
  // u32-length (or u64 when wide) byte array, returned as a view into the content.
  std::pair<const std::uint8_t*, std::size_t> bytes(bool wide = false);
  std::pair<const std::uint8_t*, std::size_t> rest();
  // Map<u16, u64> / Map<string, string> / Array<(u64, u64)> with a u32 byte length.
  std::vector<std::pair<std::uint16_t, std::uint64_t>> map_u16_u64();
  std::vector<std::pair<std::string, std::string>> map_str_str();
  std::vector<std::pair<std::uint64_t, std::uint64_t>> array_u64_u64();

  bool ok() const noexcept { return error_.empty(); }
  const std::string& error() const noexcept { return error_; }
  std::uint64_t offset() const noexcept { return base_ + pos_; }

 private:
  bool need(std::size_t n, const char* field);
  const std::uint8_t* p_;
  std::size_t size_;
  std::size_t pos_ = 0;
  std::uint64_t base_;
  std::string_view what_;
  std::string error_;
};

// Parsers of record contents (content = after the 9-byte prefix); nullopt with r.error().
std::optional<Header> parse_header(FieldReader& r);
std::optional<Schema> parse_schema(FieldReader& r);
std::optional<Channel> parse_channel(FieldReader& r);
std::optional<MessageView> parse_message(FieldReader& r);
std::optional<ChunkIndex> parse_chunk_index(FieldReader& r);
std::optional<Statistics> parse_statistics(FieldReader& r);
std::optional<SummaryOffset> parse_summary_offset(FieldReader& r);
std::optional<Footer> parse_footer(FieldReader& r);

}  // namespace apace::hil::mcap

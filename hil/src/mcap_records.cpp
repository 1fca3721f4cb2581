#include "apace/hil/mcap_records.hpp"

#include <zlib.h>

#include <cstring>
#include <limits>

namespace apace::hil::mcap {

std::string_view opcode_name(std::uint8_t opcode) noexcept {
  switch (static_cast<Opcode>(opcode)) {
    case Opcode::kHeader: return "Header";
    case Opcode::kFooter: return "Footer";
    case Opcode::kSchema: return "Schema";
    case Opcode::kChannel: return "Channel";
    case Opcode::kMessage: return "Message";
    case Opcode::kChunk: return "Chunk";
    case Opcode::kMessageIndex: return "MessageIndex";
    case Opcode::kChunkIndex: return "ChunkIndex";
    case Opcode::kAttachment: return "Attachment";
    case Opcode::kAttachmentIndex: return "AttachmentIndex";
    case Opcode::kStatistics: return "Statistics";
    case Opcode::kMetadata: return "Metadata";
    case Opcode::kMetadataIndex: return "MetadataIndex";
    case Opcode::kSummaryOffset: return "SummaryOffset";
    case Opcode::kDataEnd: return "DataEnd";
  }
  return "unknown";
}

std::string_view compression_name(Compression c) noexcept {
  switch (c) {
    case Compression::kZstd: return "zstd";
    case Compression::kLz4: return "lz4";
    case Compression::kNone: break;
  }
  return "";
}

std::optional<Compression> parse_compression(std::string_view s) noexcept {
  if (s.empty()) return Compression::kNone;
  if (s == "zstd") return Compression::kZstd;
  if (s == "lz4") return Compression::kLz4;
  return std::nullopt;
}

std::uint32_t crc32(const void* data, std::size_t size, std::uint32_t crc) noexcept {
  auto c = static_cast<uLong>(crc);
  const auto* p = static_cast<const Bytef*>(data);
  while (size > 0) {  // zlib takes uInt lengths
    const auto n = static_cast<uInt>(size > (1u << 30) ? (1u << 30) : size);
    c = ::crc32(c, p, n);
    p += n;
    size -= n;
  }
  return static_cast<std::uint32_t>(c);
}

// ---- writing --------------------------------------------------------------------------
void RecordWriter::le(std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void RecordWriter::str(std::string_view s) {
  u32(static_cast<std::uint32_t>(s.size()));
  raw(s.data(), s.size());
}
void RecordWriter::raw(const void* p, std::size_t n) {
  const auto* b = static_cast<const std::uint8_t*>(p);
  out_.insert(out_.end(), b, b + n);
}
std::size_t RecordWriter::begin_record(Opcode op) {
  const std::size_t at = out_.size();
  u8(static_cast<std::uint8_t>(op));
  u64(0);
  return at;
}
void RecordWriter::end_record(std::size_t begin) {
  const std::uint64_t len = out_.size() - begin - kRecordPrefix;
  for (int i = 0; i < 8; ++i) out_[begin + 1 + i] = static_cast<std::uint8_t>(len >> (8 * i));
}
std::size_t RecordWriter::begin_u32_length() {
  const std::size_t at = out_.size();
  u32(0);
  return at;
}
void RecordWriter::end_u32_length(std::size_t begin) {
  const auto len = static_cast<std::uint32_t>(out_.size() - begin - 4);
  for (int i = 0; i < 4; ++i) out_[begin + i] = static_cast<std::uint8_t>(len >> (8 * i));
}

void write_header(RecordWriter& w, const Header& h) {
  const auto r = w.begin_record(Opcode::kHeader);
  w.str(h.profile);
  w.str(h.library);
  w.end_record(r);
}
void write_schema(RecordWriter& w, const Schema& s) {
  const auto r = w.begin_record(Opcode::kSchema);
  w.u16(s.id);
  w.str(s.name);
  w.str(s.encoding);
  w.str(s.data);  // bytes: u32 length + content, the same layout as a string
  w.end_record(r);
}
void write_channel(RecordWriter& w, const Channel& c) {
  const auto r = w.begin_record(Opcode::kChannel);
  w.u16(c.id);
  w.u16(c.schema_id);
  w.str(c.topic);
  w.str(c.message_encoding);
  const auto m = w.begin_u32_length();
  for (const auto& [k, v] : c.metadata) {
    w.str(k);
    w.str(v);
  }
  w.end_u32_length(m);
  w.end_record(r);
}
void write_message(RecordWriter& w, const MessageView& m) {
  const auto r = w.begin_record(Opcode::kMessage);
  w.u16(m.channel_id);
  w.u32(m.sequence);
  w.u64(m.log_time_ns);
  w.u64(m.publish_time_ns);
  w.raw(m.data, m.size);
  w.end_record(r);
}
void write_chunk_index(RecordWriter& w, const ChunkIndex& c) {
  const auto r = w.begin_record(Opcode::kChunkIndex);
  w.u64(c.message_start_time);
  w.u64(c.message_end_time);
  w.u64(c.chunk_start_offset);
  w.u64(c.chunk_length);
  const auto m = w.begin_u32_length();
  for (const auto& [ch, off] : c.message_index_offsets) {
    w.u16(ch);
    w.u64(off);
  }
  w.end_u32_length(m);
  w.u64(c.message_index_length);
  w.str(c.compression);
  w.u64(c.compressed_size);
  w.u64(c.uncompressed_size);
  w.end_record(r);
}
void write_statistics(RecordWriter& w, const Statistics& s) {
  const auto r = w.begin_record(Opcode::kStatistics);
  w.u64(s.message_count);
  w.u16(s.schema_count);
  w.u32(s.channel_count);
  w.u32(s.attachment_count);
  w.u32(s.metadata_count);
  w.u32(s.chunk_count);
  w.u64(s.message_start_time);
  w.u64(s.message_end_time);
  const auto m = w.begin_u32_length();
  for (const auto& [ch, n] : s.channel_message_counts) {
    w.u16(ch);
    w.u64(n);
  }
  w.end_u32_length(m);
  w.end_record(r);
}
void write_summary_offset(RecordWriter& w, const SummaryOffset& s) {
  const auto r = w.begin_record(Opcode::kSummaryOffset);
  w.u8(s.group_opcode);
  w.u64(s.group_start);
  w.u64(s.group_length);
  w.end_record(r);
}
void write_data_end(RecordWriter& w, std::uint32_t data_crc) {
  const auto r = w.begin_record(Opcode::kDataEnd);
  w.u32(data_crc);
  w.end_record(r);
}

// ---- reading --------------------------------------------------------------------------
bool FieldReader::need(std::size_t n, const char* field) {
  if (!error_.empty()) return false;
  if (n > size_ - pos_) {
    error_ = "offset " + std::to_string(base_ + pos_) + ": " + std::string(what_) + "." + field + " needs " +
             std::to_string(n) + " bytes, the record has " + std::to_string(size_ - pos_) + " left";
    return false;
  }
  return true;
}
#define APACE_MCAP_READ_LE(T, N)                                           \
  if (!need(N, #T)) return 0;                                              \
  std::uint64_t v = 0;                                                     \
  for (int i = 0; i < (N); ++i) v |= static_cast<std::uint64_t>(p_[pos_ + i]) << (8 * i); \
  pos_ += (N);                                                             \
  return static_cast<T>(v);
std::uint8_t FieldReader::u8() { APACE_MCAP_READ_LE(std::uint8_t, 1) }
std::uint16_t FieldReader::u16() { APACE_MCAP_READ_LE(std::uint16_t, 2) }
std::uint32_t FieldReader::u32() { APACE_MCAP_READ_LE(std::uint32_t, 4) }
std::uint64_t FieldReader::u64() { APACE_MCAP_READ_LE(std::uint64_t, 8) }
#undef APACE_MCAP_READ_LE

std::pair<const std::uint8_t*, std::size_t> FieldReader::bytes(bool wide) {
  const std::uint64_t n = wide ? u64() : u32();
  if (!ok()) return {nullptr, 0};
  if (n > size_ - pos_) {
    error_ = "offset " + std::to_string(base_ + pos_) + ": " + std::string(what_) + ": a length of " + std::to_string(n) +
             " bytes exceeds the record (" + std::to_string(size_ - pos_) + " left)";
    return {nullptr, 0};
  }
  const auto* at = p_ + pos_;
  pos_ += static_cast<std::size_t>(n);
  return {at, static_cast<std::size_t>(n)};
}
std::string FieldReader::str() {
  const auto [p, n] = bytes();
  return p ? std::string(reinterpret_cast<const char*>(p), n) : std::string();
}
std::pair<const std::uint8_t*, std::size_t> FieldReader::rest() {
  if (!ok()) return {nullptr, 0};
  const auto* at = p_ + pos_;
  const std::size_t n = size_ - pos_;
  pos_ = size_;
  return {at, n};
}
std::vector<std::pair<std::uint16_t, std::uint64_t>> FieldReader::map_u16_u64() {
  std::vector<std::pair<std::uint16_t, std::uint64_t>> out;
  const std::uint64_t start = offset();
  const auto [p, n] = bytes();
  if (!p) return out;
  if (n % 10 != 0) {
    error_ = "offset " + std::to_string(start) + ": " + std::string(what_) + ": map of " + std::to_string(n) +
             " bytes is not a whole number of (u16, u64) entries";
    return out;
  }
  FieldReader sub(p, n, start + 4, what_);
  for (std::size_t i = 0; i < n / 10; ++i) {
    const auto k = sub.u16();
    out.emplace_back(k, sub.u64());
  }
  return out;
}
std::vector<std::pair<std::string, std::string>> FieldReader::map_str_str() {
  std::vector<std::pair<std::string, std::string>> out;
  const std::uint64_t start = offset();
  const auto [p, n] = bytes();
  if (!p) return out;
  FieldReader sub(p, n, start + 4, what_);
  while (sub.ok() && sub.offset() < start + 4 + n) {
    auto k = sub.str();
    auto v = sub.str();
    if (sub.ok()) out.emplace_back(std::move(k), std::move(v));
  }
  if (!sub.ok()) error_ = sub.error();
  return out;
}
std::vector<std::pair<std::uint64_t, std::uint64_t>> FieldReader::array_u64_u64() {
  std::vector<std::pair<std::uint64_t, std::uint64_t>> out;
  const std::uint64_t start = offset();
  const auto [p, n] = bytes();
  if (!p) return out;
  if (n % 16 != 0) {
    error_ = "offset " + std::to_string(start) + ": " + std::string(what_) + ": array of " + std::to_string(n) +
             " bytes is not a whole number of (u64, u64) entries";
    return out;
  }
  FieldReader sub(p, n, start + 4, what_);
  out.reserve(n / 16);
  for (std::size_t i = 0; i < n / 16; ++i) {
    const auto a = sub.u64();
    out.emplace_back(a, sub.u64());
  }
  return out;
}

std::optional<Header> parse_header(FieldReader& r) {
  Header h;
  h.profile = r.str();
  h.library = r.str();
  return r.ok() ? std::optional<Header>(std::move(h)) : std::nullopt;
}
std::optional<Schema> parse_schema(FieldReader& r) {
  Schema s;
  s.id = r.u16();
  s.name = r.str();
  s.encoding = r.str();
  s.data = r.str();
  return r.ok() ? std::optional<Schema>(std::move(s)) : std::nullopt;
}
std::optional<Channel> parse_channel(FieldReader& r) {
  Channel c;
  c.id = r.u16();
  c.schema_id = r.u16();
  c.topic = r.str();
  c.message_encoding = r.str();
  c.metadata = r.map_str_str();
  return r.ok() ? std::optional<Channel>(std::move(c)) : std::nullopt;
}
std::optional<MessageView> parse_message(FieldReader& r) {
  MessageView m;
  m.channel_id = r.u16();
  m.sequence = r.u32();
  m.log_time_ns = r.u64();
  m.publish_time_ns = r.u64();
  const auto [p, n] = r.rest();
  m.data = p;
  m.size = n;
  return r.ok() ? std::optional<MessageView>(m) : std::nullopt;
}
std::optional<ChunkIndex> parse_chunk_index(FieldReader& r) {
  ChunkIndex c;
  c.message_start_time = r.u64();
  c.message_end_time = r.u64();
  c.chunk_start_offset = r.u64();
  c.chunk_length = r.u64();
  c.message_index_offsets = r.map_u16_u64();
  c.message_index_length = r.u64();
  c.compression = r.str();
  c.compressed_size = r.u64();
  c.uncompressed_size = r.u64();
  return r.ok() ? std::optional<ChunkIndex>(std::move(c)) : std::nullopt;
}
std::optional<Statistics> parse_statistics(FieldReader& r) {
  Statistics s;
  s.message_count = r.u64();
  s.schema_count = r.u16();
  s.channel_count = r.u32();
  s.attachment_count = r.u32();
  s.metadata_count = r.u32();
  s.chunk_count = r.u32();
  s.message_start_time = r.u64();
  s.message_end_time = r.u64();
  s.channel_message_counts = r.map_u16_u64();
  return r.ok() ? std::optional<Statistics>(std::move(s)) : std::nullopt;
}
std::optional<SummaryOffset> parse_summary_offset(FieldReader& r) {
  SummaryOffset s;
  s.group_opcode = r.u8();
  s.group_start = r.u64();
  s.group_length = r.u64();
  return r.ok() ? std::optional<SummaryOffset>(s) : std::nullopt;
}
std::optional<Footer> parse_footer(FieldReader& r) {
  Footer f;
  f.summary_start = r.u64();
  f.summary_offset_start = r.u64();
  f.summary_crc = r.u32();
  return r.ok() ? std::optional<Footer>(f) : std::nullopt;
}

}  // namespace apace::hil::mcap

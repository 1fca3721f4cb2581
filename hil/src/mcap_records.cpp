#include "apace/hil/mcap_records.hpp"

#include <zlib.h>

#include <cstring>
#include <limits>
#include <tuple>
#include <type_traits>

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

// ---- one field list per record ------------------------------------------------------
// The writer and the parser walk the same list (Emit writes each field, Take reads it), so
// the two cannot disagree on a record's layout.
namespace {
template <class T, class U>
constexpr bool kIs = std::is_same_v<std::remove_const_t<T>, U>;

template <class F, class R>
  requires kIs<R, Header>
void visit_fields(F& f, R& h) {
  f(h.profile);
  f(h.library);
}
template <class F, class R>
  requires kIs<R, Schema>
void visit_fields(F& f, R& s) {
  f(s.id);
  f(s.name);
  f(s.encoding);
  f(s.data);  // bytes: u32 length + content, the same layout as a string
}
template <class F, class R>
  requires kIs<R, Channel>
void visit_fields(F& f, R& c) {
  f(c.id);
  f(c.schema_id);
  f(c.topic);
  f(c.message_encoding);
  f(c.metadata);
}
template <class F, class R>
  requires kIs<R, MessageView>
void visit_fields(F& f, R& m) {
  f(m.channel_id);
  f(m.sequence);
  f(m.log_time_ns);
  f(m.publish_time_ns);
  f.rest(m.data, m.size);
}
template <class F, class R>
  requires kIs<R, ChunkIndex>
void visit_fields(F& f, R& c) {
  f(c.message_start_time);
  f(c.message_end_time);
  f(c.chunk_start_offset);
  f(c.chunk_length);
  f(c.message_index_offsets);
  f(c.message_index_length);
  f(c.compression);
  f(c.compressed_size);
  f(c.uncompressed_size);
}
template <class F, class R>
  requires kIs<R, Statistics>
void visit_fields(F& f, R& s) {
  f(s.message_count);
  f(s.schema_count);
  f(s.channel_count);
  f(s.attachment_count);
  f(s.metadata_count);
  f(s.chunk_count);
  f(s.message_start_time);
  f(s.message_end_time);
  f(s.channel_message_counts);
}
template <class F, class R>
  requires kIs<R, SummaryOffset>
void visit_fields(F& f, R& s) {
  f(s.group_opcode);
  f(s.group_start);
  f(s.group_length);
}
template <class F, class R>
  requires kIs<R, Footer>
void visit_fields(F& f, R& s) {
  f(s.summary_start);
  f(s.summary_offset_start);
  f(s.summary_crc);
}

struct Emit {
  RecordWriter& w;
  void operator()(std::uint8_t v) { w.u8(v); }
  void operator()(std::uint16_t v) { w.u16(v); }
  void operator()(std::uint32_t v) { w.u32(v); }
  void operator()(std::uint64_t v) { w.u64(v); }
  void operator()(const std::string& v) { w.str(v); }
  template <class K, class V>
  void operator()(const std::vector<std::pair<K, V>>& map) {  // u32 byte length, then the entries
    const auto at = w.begin_u32_length();
    for (const auto& [k, v] : map) {
      (*this)(k);
      (*this)(v);
    }
    w.end_u32_length(at);
  }
  void rest(const std::uint8_t* data, std::size_t size) { w.raw(data, size); }
};

struct Take {
  FieldReader& r;
  void operator()(std::uint8_t& v) { v = r.u8(); }
  void operator()(std::uint16_t& v) { v = r.u16(); }
  void operator()(std::uint32_t& v) { v = r.u32(); }
  void operator()(std::uint64_t& v) { v = r.u64(); }
  void operator()(std::string& v) { v = r.str(); }
  void operator()(std::vector<std::pair<std::uint16_t, std::uint64_t>>& v) { v = r.map_u16_u64(); }
  void operator()(std::vector<std::pair<std::string, std::string>>& v) { v = r.map_str_str(); }
  void rest(const std::uint8_t*& data, std::size_t& size) { std::tie(data, size) = r.rest(); }
};

template <class R>
void emit_record(RecordWriter& w, Opcode op, const R& record) {
  const auto at = w.begin_record(op);
  Emit emit{w};
  visit_fields(emit, record);
  w.end_record(at);
}
template <class R>
std::optional<R> read_fields(FieldReader& r) {
  R record;
  Take take{r};
  visit_fields(take, record);
  return r.ok() ? std::optional<R>(std::move(record)) : std::nullopt;
}
}  // namespace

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

void write_header(RecordWriter& w, const Header& h) { emit_record(w, Opcode::kHeader, h); }
void write_schema(RecordWriter& w, const Schema& s) { emit_record(w, Opcode::kSchema, s); }
void write_channel(RecordWriter& w, const Channel& c) { emit_record(w, Opcode::kChannel, c); }
void write_message(RecordWriter& w, const MessageView& m) { emit_record(w, Opcode::kMessage, m); }
void write_chunk_index(RecordWriter& w, const ChunkIndex& c) { emit_record(w, Opcode::kChunkIndex, c); }
void write_statistics(RecordWriter& w, const Statistics& s) { emit_record(w, Opcode::kStatistics, s); }
void write_summary_offset(RecordWriter& w, const SummaryOffset& s) { emit_record(w, Opcode::kSummaryOffset, s); }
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

std::optional<Header> parse_header(FieldReader& r) { return read_fields<Header>(r); }
std::optional<Schema> parse_schema(FieldReader& r) { return read_fields<Schema>(r); }
std::optional<Channel> parse_channel(FieldReader& r) { return read_fields<Channel>(r); }
std::optional<MessageView> parse_message(FieldReader& r) { return read_fields<MessageView>(r); }
std::optional<ChunkIndex> parse_chunk_index(FieldReader& r) { return read_fields<ChunkIndex>(r); }
std::optional<Statistics> parse_statistics(FieldReader& r) { return read_fields<Statistics>(r); }
std::optional<SummaryOffset> parse_summary_offset(FieldReader& r) { return read_fields<SummaryOffset>(r); }
std::optional<Footer> parse_footer(FieldReader& r) { return read_fields<Footer>(r); }
}  // namespace apace::hil::mcap

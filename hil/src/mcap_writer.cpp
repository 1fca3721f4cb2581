#include "apace/hil/mcap_writer.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <map>

#include "apace/hil/mcap_compression.hpp"

namespace apace::hil::mcap {

struct McapWriter::Impl {
  std::FILE* file = nullptr;
  std::string path;
  WriterOptions options;
  Compressor compressor{Compression::kNone};
  std::uint64_t offset = 0;    // bytes written so far
  std::uint32_t data_crc = 0;  // of everything from the leading magic on
  std::vector<Schema> schemas;
  std::vector<Channel> channels;
  Statistics stats;
  std::map<std::uint16_t, std::uint64_t> channel_counts;
  std::vector<ChunkIndex> chunk_indexes;
  // The open chunk: its records, per-channel message index, time range.
  std::vector<std::uint8_t> chunk;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index_entries;
  std::uint64_t chunk_start = 0, chunk_end = 0;
  std::vector<std::uint8_t> compressed, scratch;
  WriterStats writer_stats;

  Status put(const void* p, std::size_t n, bool in_data_section = true) {
    if (n && std::fwrite(p, 1, n, file) != n)
      return make_error(ErrorCode::kIoError, path + ": write failed at offset " + std::to_string(offset) + ": " +
                                                 std::strerror(errno));
    if (in_data_section) data_crc = crc32(p, n, data_crc);
    offset += n;
    writer_stats.file_bytes = offset;
    return {};
  }
  Status put(const std::vector<std::uint8_t>& v, bool in_data_section = true) {
    return put(v.data(), v.size(), in_data_section);
  }
  Status sync() {
    if (std::fflush(file) != 0)
      return make_error(ErrorCode::kIoError, path + ": flush failed: " + std::strerror(errno));
    return {};
  }

  Status write_chunk() {
    if (chunk.empty()) return {};
    std::string err;
    if (!compressor.compress(chunk.data(), chunk.size(), compressed, err))
      return make_error(ErrorCode::kIoError, path + ": chunk compression failed: " + err);
    ChunkIndex ci;
    ci.message_start_time = chunk_start;
    ci.message_end_time = chunk_end;
    ci.chunk_start_offset = offset;
    ci.compression = std::string(compression_name(options.compression));
    ci.compressed_size = compressed.size();
    ci.uncompressed_size = chunk.size();
    // The chunk record's fixed fields; the compressed records follow it directly.
    scratch.clear();
    RecordWriter w(scratch);
    w.u8(static_cast<std::uint8_t>(Opcode::kChunk));
    const std::uint64_t content = 8 + 8 + 8 + 4 + 4 + ci.compression.size() + 8 + compressed.size();
    w.u64(content);
    w.u64(chunk_start);
    w.u64(chunk_end);
    w.u64(chunk.size());
    w.u32(crc32(chunk.data(), chunk.size()));
    w.str(ci.compression);
    w.u64(compressed.size());
    ci.chunk_length = kRecordPrefix + content;
    if (auto s = put(scratch); !s) return s;
    if (auto s = put(compressed); !s) return s;
    // Message indexes, one per channel in the chunk, right after it.
    scratch.clear();
    const std::uint64_t index_start = offset;
    for (const auto& [channel, entries] : chunk_index_entries) {
      ci.message_index_offsets.emplace_back(channel, index_start + scratch.size());
      const auto r = w.begin_record(Opcode::kMessageIndex);
      w.u16(channel);
      w.u32(static_cast<std::uint32_t>(entries.size() * 16));
      for (const auto& [t, off] : entries) {
        w.u64(t);
        w.u64(off);
      }
      w.end_record(r);
    }
    ci.message_index_length = scratch.size();
    if (auto s = put(scratch); !s) return s;
    writer_stats.uncompressed_bytes += chunk.size();
    ++writer_stats.chunks;
    ++stats.chunk_count;
    chunk_indexes.push_back(std::move(ci));
    chunk.clear();
    chunk_index_entries.clear();
    return sync();
  }
};

McapWriter::McapWriter() = default;
McapWriter::McapWriter(McapWriter&&) noexcept = default;
McapWriter& McapWriter::operator=(McapWriter&& o) noexcept {
  if (this != &o) {
    if (impl_ && impl_->file) (void)close();
    impl_ = std::move(o.impl_);
  }
  return *this;
}
McapWriter::~McapWriter() {
  if (impl_ && impl_->file) (void)close();
}

Result<McapWriter> McapWriter::open(const std::string& path, const WriterOptions& options) {
  McapWriter w;
  w.impl_ = std::make_unique<Impl>();
  auto& m = *w.impl_;
  m.path = path;
  m.options = options;
  m.compressor = Compressor(options.compression, options.zstd_level);
  m.file = std::fopen(path.c_str(), "wb");
  if (!m.file) return make_error(ErrorCode::kIoError, path + ": cannot create: " + std::strerror(errno));
  std::vector<std::uint8_t> head(kMagic.begin(), kMagic.end());
  RecordWriter rw(head);
  write_header(rw, Header{options.profile, options.library});
  if (auto s = m.put(head); !s) return Unexpected<Error>{s.error()};
  if (auto s = m.sync(); !s) return Unexpected<Error>{s.error()};
  return w;
}

bool McapWriter::is_open() const noexcept { return impl_ && impl_->file; }
const WriterStats& McapWriter::stats() const noexcept {
  static const WriterStats kNone{};
  return impl_ ? impl_->writer_stats : kNone;
}

Result<std::uint16_t> McapWriter::add_schema(const std::string& name, const std::string& encoding,
                                             const std::string& data) {
  if (!is_open()) return make_error(ErrorCode::kNotConfigured, "mcap writer: not open");
  auto& m = *impl_;
  if (m.schemas.size() >= 0xFFFE) return make_error(ErrorCode::kCapacityExceeded, "mcap writer: too many schemas");
  Schema s{static_cast<std::uint16_t>(m.schemas.size() + 1), name, encoding, data};
  std::vector<std::uint8_t> rec;
  RecordWriter rw(rec);
  write_schema(rw, s);
  if (auto st = m.put(rec); !st) return Unexpected<Error>{st.error()};
  if (auto st = m.sync(); !st) return Unexpected<Error>{st.error()};
  m.schemas.push_back(std::move(s));
  ++m.stats.schema_count;
  return m.schemas.back().id;
}

Result<std::uint16_t> McapWriter::add_channel(std::uint16_t schema_id, const std::string& topic,
                                              const std::string& message_encoding,
                                              const std::vector<std::pair<std::string, std::string>>& metadata) {
  if (!is_open()) return make_error(ErrorCode::kNotConfigured, "mcap writer: not open");
  auto& m = *impl_;
  if (schema_id > m.schemas.size())
    return make_error(ErrorCode::kInvalidArgument, "mcap writer: channel " + topic + ": unknown schema id " +
                                                       std::to_string(schema_id));
  if (m.channels.size() >= 0xFFFF) return make_error(ErrorCode::kCapacityExceeded, "mcap writer: too many channels");
  Channel c{static_cast<std::uint16_t>(m.channels.size()), schema_id, topic, message_encoding, metadata};
  std::vector<std::uint8_t> rec;
  RecordWriter rw(rec);
  write_channel(rw, c);
  if (auto st = m.put(rec); !st) return Unexpected<Error>{st.error()};
  if (auto st = m.sync(); !st) return Unexpected<Error>{st.error()};
  m.channels.push_back(std::move(c));
  ++m.stats.channel_count;
  return m.channels.back().id;
}

Status McapWriter::write(const MessageView& msg) {
  if (!is_open()) return make_error(ErrorCode::kNotConfigured, "mcap writer: not open");
  auto& m = *impl_;
  if (msg.channel_id >= m.channels.size())
    return make_error(ErrorCode::kInvalidArgument, "mcap writer: unknown channel id " + std::to_string(msg.channel_id));
  if (!m.chunk.empty() && m.chunk.size() + kRecordPrefix + 22 + msg.size > m.options.chunk_size) {
    if (auto s = m.write_chunk(); !s) return s;
  }
  if (m.chunk.empty()) {
    m.chunk_start = msg.log_time_ns;
    m.chunk_end = msg.log_time_ns;
    m.chunk.reserve(std::max(m.options.chunk_size, msg.size + 64));
  }
  m.chunk_index_entries[msg.channel_id].emplace_back(msg.log_time_ns, m.chunk.size());
  RecordWriter rw(m.chunk);
  write_message(rw, msg);
  m.chunk_start = std::min(m.chunk_start, msg.log_time_ns);
  m.chunk_end = std::max(m.chunk_end, msg.log_time_ns);
  if (m.stats.message_count == 0) {
    m.stats.message_start_time = msg.log_time_ns;
    m.stats.message_end_time = msg.log_time_ns;
  }
  m.stats.message_start_time = std::min(m.stats.message_start_time, msg.log_time_ns);
  m.stats.message_end_time = std::max(m.stats.message_end_time, msg.log_time_ns);
  ++m.stats.message_count;
  ++m.channel_counts[msg.channel_id];
  ++m.writer_stats.messages;
  if (m.chunk.size() >= m.options.chunk_size) return m.write_chunk();
  return {};
}

Status McapWriter::flush() {
  if (!is_open()) return make_error(ErrorCode::kNotConfigured, "mcap writer: not open");
  return impl_->write_chunk();
}

Status McapWriter::close() {
  if (!is_open()) return make_error(ErrorCode::kNotConfigured, "mcap writer: not open");
  auto& m = *impl_;
  Status result = m.write_chunk();
  std::vector<std::uint8_t> out;
  RecordWriter w(out);
  if (result) {
    write_data_end(w, m.data_crc);
    result = m.put(out, false);
  }
  if (result) {
    // Summary: one group per record kind, each listed in the summary offset section.
    out.clear();
    const std::uint64_t summary_start = m.offset;
    std::vector<SummaryOffset> groups;
    auto group = [&](Opcode op, auto&& emit) {
      const std::size_t begin = out.size();
      emit();
      if (out.size() > begin)
        groups.push_back({static_cast<std::uint8_t>(op), summary_start + begin, out.size() - begin});
    };
    group(Opcode::kSchema, [&] { for (const auto& s : m.schemas) write_schema(w, s); });
    group(Opcode::kChannel, [&] { for (const auto& c : m.channels) write_channel(w, c); });
    m.stats.channel_message_counts.assign(m.channel_counts.begin(), m.channel_counts.end());
    group(Opcode::kStatistics, [&] { write_statistics(w, m.stats); });
    group(Opcode::kChunkIndex, [&] { for (const auto& c : m.chunk_indexes) write_chunk_index(w, c); });
    const std::uint64_t summary_offset_start = summary_start + out.size();
    for (const auto& g : groups) write_summary_offset(w, g);
    // Footer; its CRC covers the summary through the footer's summary_offset_start field.
    w.u8(static_cast<std::uint8_t>(Opcode::kFooter));
    w.u64(kFooterContent);
    w.u64(summary_start);
    w.u64(summary_offset_start);
    w.u32(crc32(out.data(), out.size()));
    w.raw(kMagic.data(), kMagic.size());
    result = m.put(out, false);
  }
  if (std::fclose(m.file) != 0 && result)
    result = make_error(ErrorCode::kIoError, m.path + ": close failed: " + std::strerror(errno));
  m.file = nullptr;
  return result;
}

}  // namespace apace::hil::mcap

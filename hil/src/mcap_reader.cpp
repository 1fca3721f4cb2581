#include "apace/hil/mcap_reader.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <set>

#include "apace/hil/mcap_compression.hpp"

namespace apace::hil::mcap {
namespace {

std::string at(std::uint64_t offset) { return "offset " + std::to_string(offset) + ": "; }

Unexpected<Error> parse_error(std::uint64_t offset, const std::string& what) {
  return make_error(ErrorCode::kParseError, at(offset) + what);
}

// One record's prefix, checked against the bytes available up to `limit`.
struct RecordSpan {
  std::uint8_t opcode = 0;
  std::uint64_t offset = 0;   // of the opcode
  std::uint64_t content = 0;  // offset of the content
  std::uint64_t length = 0;   // content length
  std::uint64_t end() const { return content + length; }
};
Result<RecordSpan> record_at(const std::uint8_t* data, std::uint64_t offset, std::uint64_t limit, std::uint64_t base,
                             const char* where) {
  if (limit - offset < kRecordPrefix)
    return parse_error(base + offset, std::string("truncated ") + where + ": " + std::to_string(limit - offset) +
                                          " bytes left, a record prefix needs 9");
  RecordSpan r;
  r.opcode = data[offset];
  r.offset = offset;
  r.content = offset + kRecordPrefix;
  for (int i = 0; i < 8; ++i) r.length |= static_cast<std::uint64_t>(data[offset + 1 + i]) << (8 * i);
  if (r.length > limit - r.content)
    return parse_error(base + offset, std::string(opcode_name(r.opcode)) + " record (opcode 0x" +
                                          [&] { char b[3]; std::snprintf(b, sizeof b, "%02x", r.opcode); return std::string(b); }() +
                                          ") of " + std::to_string(r.length) + " bytes runs past the end of the " + where +
                                          " (" + std::to_string(limit - r.content) + " bytes left): truncated");
  return r;
}

template <class T, class Parse>
Result<T> parse_record(const std::uint8_t* data, const RecordSpan& r, std::uint64_t base, Parse parse) {
  FieldReader fr(data + r.content, static_cast<std::size_t>(r.length), base + r.content, opcode_name(r.opcode));
  auto v = parse(fr);
  if (!v) return make_error(ErrorCode::kParseError, fr.error());
  return std::move(*v);
}

}  // namespace

struct McapReader::Mapping {
  void* addr = nullptr;
  std::size_t size = 0;
  ~Mapping() {
    if (addr && size) ::munmap(addr, size);
  }
};

Result<McapReader> McapReader::open_file(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return make_error(ErrorCode::kIoError, path + ": cannot open: " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int e = errno;
    ::close(fd);
    return make_error(ErrorCode::kIoError, path + ": cannot stat: " + std::strerror(e));
  }
  auto mapping = std::make_shared<Mapping>();
  mapping->size = static_cast<std::size_t>(st.st_size);
  if (mapping->size > 0) {
    void* p = ::mmap(nullptr, mapping->size, PROT_READ, MAP_PRIVATE, fd, 0);
    if (p == MAP_FAILED) {
      const int e = errno;
      ::close(fd);
      mapping->size = 0;
      return make_error(ErrorCode::kIoError, path + ": cannot map: " + std::strerror(e));
    }
    mapping->addr = p;
    ::madvise(p, mapping->size, MADV_SEQUENTIAL);
  }
  ::close(fd);
  auto r = from_bytes(static_cast<const std::uint8_t*>(mapping->addr), mapping->size);
  if (!r) return make_error(r.error().code, path + ": " + r.error().message);
  r->mapping_ = std::move(mapping);
  return r;
}

Result<McapReader> McapReader::from_bytes(const std::uint8_t* data, std::size_t size) {
  McapReader r;
  r.data_ = data;
  r.size_ = size;
  if (size < kMagic.size())
    return parse_error(0, "not an MCAP file: " + std::to_string(size) + " bytes, shorter than the 8-byte magic");
  if (std::memcmp(data, kMagic.data(), 5) != 0 || std::memcmp(data + 6, kMagic.data() + 6, 2) != 0)
    return parse_error(0, "not an MCAP file (no MCAP magic)");
  if (data[kVersionByte] != kMagic[kVersionByte])
    return parse_error(kVersionByte, std::string("MCAP major version '") + static_cast<char>(data[kVersionByte]) +
                                         "' is not supported (this reader reads version '0')");
  auto rec = record_at(data, kMagic.size(), size, 0, "file");
  if (!rec) return Unexpected<Error>{rec.error()};
  if (rec->opcode != static_cast<std::uint8_t>(Opcode::kHeader))
    return parse_error(kMagic.size(), "the first record is " + std::string(opcode_name(rec->opcode)) + ", not Header");
  auto h = parse_record<Header>(data, *rec, 0, parse_header);
  if (!h) return Unexpected<Error>{h.error()};
  r.header_ = std::move(*h);
  r.first_record_ = rec->end();
  return r;
}

Status McapReader::parse_chunk(std::uint64_t offset, std::uint64_t length, std::vector<std::uint8_t>& buffer,
                               std::vector<MessageView>& messages, std::vector<Schema>* schemas,
                               std::vector<Channel>* channels) const {
  const std::uint64_t content = offset + kRecordPrefix;
  FieldReader fr(data_ + content, static_cast<std::size_t>(length), content, "Chunk");
  fr.u64();  // message_start_time
  fr.u64();  // message_end_time
  const std::uint64_t uncompressed_size = fr.u64();
  const std::uint32_t crc = fr.u32();
  const std::string compression = fr.str();
  const std::uint64_t records_at = fr.offset();
  const auto [records, records_size] = fr.bytes(true);
  if (!fr.ok()) return make_error(ErrorCode::kParseError, fr.error());
  const auto kind = parse_compression(compression);
  if (!kind) return parse_error(offset, "Chunk: unknown compression '" + compression + "'");
  if (uncompressed_size > kMaxChunkBytes)
    return parse_error(offset, "Chunk: uncompressed size " + std::to_string(uncompressed_size) + " exceeds the " +
                                   std::to_string(kMaxChunkBytes) + "-byte limit");
  std::string err;
  if (!decompress(*kind, records, records_size, static_cast<std::size_t>(uncompressed_size), buffer, err))
    return parse_error(records_at, "Chunk: " + err);
  if (crc != 0 && verify_crcs_) {
    const std::uint32_t actual = crc32(buffer.data(), buffer.size());
    if (actual != crc)
      return parse_error(offset, "Chunk: CRC mismatch (stored " + std::to_string(crc) + ", computed " +
                                     std::to_string(actual) + "): corrupted");
  }
  // Records inside the chunk: offsets reported as "chunk at X + Y".
  std::uint64_t pos = 0;
  const std::uint64_t limit = buffer.size();
  while (pos < limit) {
    auto rec = record_at(buffer.data(), pos, limit, 0, "chunk");
    if (!rec)
      return parse_error(offset, "in the chunk, record at uncompressed offset " + std::to_string(pos) + ": " +
                                     rec.error().message);
    FieldReader in(buffer.data() + rec->content, static_cast<std::size_t>(rec->length), rec->content,
                   opcode_name(rec->opcode));
    const auto fail = [&](const std::string& what) {
      return parse_error(offset, "in the chunk, uncompressed offset " + std::to_string(pos) + ": " + what);
    };
    switch (static_cast<Opcode>(rec->opcode)) {
      case Opcode::kMessage: {
        auto m = parse_message(in);
        if (!m) return fail(in.error());
        messages.push_back(*m);
        break;
      }
      case Opcode::kSchema: {
        auto s = parse_schema(in);
        if (!s) return fail(in.error());
        if (schemas) schemas->push_back(std::move(*s));
        break;
      }
      case Opcode::kChannel: {
        auto c = parse_channel(in);
        if (!c) return fail(in.error());
        if (channels) channels->push_back(std::move(*c));
        break;
      }
      default:
        break;  // other records are skipped, as the specification asks of readers
    }
    pos = rec->end();
  }
  return {};
}

Status McapReader::scan(const ScanCallbacks& cb, ScanProgress* progress) const {
  ScanProgress local;
  ScanProgress& p = progress ? *progress : local;
  p = ScanProgress{};
  p.valid_end = first_record_;
  std::set<std::uint16_t> schema_ids, channel_ids;
  std::vector<std::uint8_t> buffer;
  std::vector<MessageView> messages;
  std::vector<Schema> schemas;
  std::vector<Channel> channels;
  const auto add_schema = [&](const Schema& s, std::uint64_t where) -> Status {
    if (s.id == 0) return parse_error(where, "Schema id 0 is reserved");
    schema_ids.insert(s.id);
    if (cb.schema) cb.schema(s);
    return {};
  };
  const auto add_channel = [&](const Channel& c, std::uint64_t where) -> Status {
    if (c.schema_id != 0 && schema_ids.count(c.schema_id) == 0)
      return parse_error(where, "Channel " + std::to_string(c.id) + " (" + c.topic + ") names schema " +
                                    std::to_string(c.schema_id) + ", which no earlier Schema record defines");
    channel_ids.insert(c.id);
    if (cb.channel) cb.channel(c);
    return {};
  };
  const auto deliver = [&](const MessageView& m, std::uint64_t where) -> Result<bool> {
    if (channel_ids.count(m.channel_id) == 0)
      return parse_error(where, "Message on channel " + std::to_string(m.channel_id) +
                                    ", which no earlier Channel record defines");
    ++p.messages;
    return cb.message ? cb.message(m) : true;
  };

  std::uint64_t pos = first_record_;
  while (true) {
    if (pos == size_)
      return parse_error(pos, "the file ends without a Data End record and footer: truncated "
                              "(apace-log recover FILE rebuilds the summary)");
    auto rec = record_at(data_, pos, size_, 0, "file");
    if (!rec) return Unexpected<Error>{rec.error()};
    switch (static_cast<Opcode>(rec->opcode)) {
      case Opcode::kSchema: {
        auto s = parse_record<Schema>(data_, *rec, 0, parse_schema);
        if (!s) return Unexpected<Error>{s.error()};
        if (auto st = add_schema(*s, pos); !st) return st;
        break;
      }
      case Opcode::kChannel: {
        auto c = parse_record<Channel>(data_, *rec, 0, parse_channel);
        if (!c) return Unexpected<Error>{c.error()};
        if (auto st = add_channel(*c, pos); !st) return st;
        break;
      }
      case Opcode::kMessage: {
        auto m = parse_record<MessageView>(data_, *rec, 0, parse_message);
        if (!m) return Unexpected<Error>{m.error()};
        auto d = deliver(*m, pos);
        if (!d) return Unexpected<Error>{d.error()};
        if (!*d) return {};
        break;
      }
      case Opcode::kChunk: {
        messages.clear();
        schemas.clear();
        channels.clear();
        if (auto st = parse_chunk(pos, rec->length, buffer, messages, &schemas, &channels); !st) return st;
        for (const auto& s : schemas)
          if (auto st = add_schema(s, pos); !st) return st;
        for (const auto& c : channels)
          if (auto st = add_channel(c, pos); !st) return st;
        for (const auto& m : messages) {  // chunk messages were all checked before any is delivered
          if (channel_ids.count(m.channel_id) == 0)
            return parse_error(pos, "Chunk: a Message on channel " + std::to_string(m.channel_id) +
                                        ", which no earlier Channel record defines");
        }
        ++p.chunks;
        p.valid_end = rec->end();
        for (const auto& m : messages) {
          auto d = deliver(m, pos);
          if (!d) return Unexpected<Error>{d.error()};
          if (!*d) return {};
        }
        break;
      }
      case Opcode::kHeader:
        return parse_error(pos, "a second Header record");
      case Opcode::kFooter:
        return parse_error(pos, "Footer before the Data End record");
      case Opcode::kDataEnd: {
        FieldReader fr(data_ + rec->content, static_cast<std::size_t>(rec->length), rec->content, "DataEnd");
        const std::uint32_t crc = fr.u32();
        if (!fr.ok()) return make_error(ErrorCode::kParseError, fr.error());
        if (crc != 0 && verify_crcs_) {
          const std::uint32_t actual = crc32(data_, static_cast<std::size_t>(pos));
          if (actual != crc)
            return parse_error(pos, "data section CRC mismatch (stored " + std::to_string(crc) + ", computed " +
                                        std::to_string(actual) + "): corrupted");
        }
        p.valid_end = pos;
        p.data_end = true;
        // The summary is checked by read_summary(); here only that the footer and magic are there.
        if (size_ < rec->end() + kRecordPrefix + kFooterContent + kMagic.size())
          return parse_error(rec->end(), "the file ends after Data End without a footer: truncated");
        const std::uint64_t footer = size_ - kMagic.size() - kRecordPrefix - kFooterContent;
        if (data_[footer] != static_cast<std::uint8_t>(Opcode::kFooter) ||
            std::memcmp(data_ + size_ - kMagic.size(), kMagic.data(), kMagic.size()) != 0)
          return parse_error(footer, "no footer and trailing magic at the end of the file");
        p.footer = true;
        return {};
      }
      default:
        break;  // message indexes, attachments, metadata: not needed for a linear read
    }
    p.valid_end = rec->end();
    pos = rec->end();
  }
}

Result<Summary> McapReader::read_summary() const {
  const std::uint64_t tail = kRecordPrefix + kFooterContent + kMagic.size();
  if (size_ < first_record_ + tail)
    return parse_error(size_, "the file is too short for a footer: truncated (apace-log recover FILE rebuilds it)");
  if (std::memcmp(data_ + size_ - kMagic.size(), kMagic.data(), kMagic.size()) != 0)
    return parse_error(size_ - kMagic.size(), "no trailing magic: the file is truncated or was not closed "
                                              "(apace-log recover FILE rebuilds the summary)");
  const std::uint64_t footer_at = size_ - tail;
  auto rec = record_at(data_, footer_at, size_ - kMagic.size(), 0, "file");
  if (!rec) return Unexpected<Error>{rec.error()};
  if (rec->opcode != static_cast<std::uint8_t>(Opcode::kFooter) || rec->length != kFooterContent)
    return parse_error(footer_at, "no Footer record before the trailing magic");
  auto footer = parse_record<Footer>(data_, *rec, 0, parse_footer);
  if (!footer) return Unexpected<Error>{footer.error()};
  Summary summary;
  if (footer->summary_start == 0) return parse_error(footer_at, "the file has no summary section");
  if (footer->summary_start < first_record_ || footer->summary_start > footer_at)
    return parse_error(footer_at + kRecordPrefix, "Footer: summary_start " + std::to_string(footer->summary_start) +
                                                      " lies outside the file's records");
  if (footer->summary_offset_start != 0 &&
      (footer->summary_offset_start < footer->summary_start || footer->summary_offset_start > footer_at))
    return parse_error(footer_at + kRecordPrefix + 8, "Footer: summary_offset_start " +
                                                          std::to_string(footer->summary_offset_start) +
                                                          " lies outside the summary");
  if (footer->summary_crc != 0 && verify_crcs_) {
    const std::uint64_t n = footer_at + kRecordPrefix + 16 - footer->summary_start;
    const std::uint32_t actual = crc32(data_ + footer->summary_start, static_cast<std::size_t>(n));
    if (actual != footer->summary_crc)
      return parse_error(footer->summary_start, "summary CRC mismatch (stored " + std::to_string(footer->summary_crc) +
                                                    ", computed " + std::to_string(actual) + "): corrupted");
  }
  std::uint64_t pos = footer->summary_start;
  while (pos < footer_at) {
    auto r = record_at(data_, pos, footer_at, 0, "summary");
    if (!r) return Unexpected<Error>{r.error()};
    switch (static_cast<Opcode>(r->opcode)) {
      case Opcode::kSchema: {
        auto s = parse_record<Schema>(data_, *r, 0, parse_schema);
        if (!s) return Unexpected<Error>{s.error()};
        summary.schemas.push_back(std::move(*s));
        break;
      }
      case Opcode::kChannel: {
        auto c = parse_record<Channel>(data_, *r, 0, parse_channel);
        if (!c) return Unexpected<Error>{c.error()};
        summary.channels.push_back(std::move(*c));
        break;
      }
      case Opcode::kStatistics: {
        auto s = parse_record<Statistics>(data_, *r, 0, parse_statistics);
        if (!s) return Unexpected<Error>{s.error()};
        summary.statistics = std::move(*s);
        break;
      }
      case Opcode::kChunkIndex: {
        auto c = parse_record<ChunkIndex>(data_, *r, 0, parse_chunk_index);
        if (!c) return Unexpected<Error>{c.error()};
        if (c->chunk_start_offset < first_record_ || c->chunk_length > footer->summary_start ||
            c->chunk_start_offset > footer->summary_start - c->chunk_length)
          return parse_error(pos, "ChunkIndex: chunk at " + std::to_string(c->chunk_start_offset) + " (" +
                                      std::to_string(c->chunk_length) + " bytes) lies outside the data section");
        summary.chunk_indexes.push_back(std::move(*c));
        break;
      }
      case Opcode::kSummaryOffset: {
        auto s = parse_record<SummaryOffset>(data_, *r, 0, parse_summary_offset);
        if (!s) return Unexpected<Error>{s.error()};
        summary.summary_offsets.push_back(*s);
        break;
      }
      default:
        break;
    }
    pos = r->end();
  }
  return summary;
}

Status McapReader::read_chunk(const ChunkIndex& index, const Summary& summary,
                              const std::function<bool(const MessageView&)>& message) const {
  const std::uint64_t at_ = index.chunk_start_offset;
  if (at_ > size_ || index.chunk_length > size_ - at_)
    return parse_error(at_, "ChunkIndex points past the end of the file");
  auto rec = record_at(data_, at_, at_ + index.chunk_length, 0, "indexed chunk");
  if (!rec) return Unexpected<Error>{rec.error()};
  if (rec->opcode != static_cast<std::uint8_t>(Opcode::kChunk))
    return parse_error(at_, "ChunkIndex points at a " + std::string(opcode_name(rec->opcode)) + " record, not a Chunk");
  std::vector<std::uint8_t> buffer;
  std::vector<MessageView> messages;
  if (auto st = parse_chunk(at_, rec->length, buffer, messages, nullptr, nullptr); !st) return st;
  for (const auto& m : messages) {
    const bool known = std::any_of(summary.channels.begin(), summary.channels.end(),
                                   [&](const Channel& c) { return c.id == m.channel_id; });
    if (!known) return parse_error(at_, "Chunk: a Message on channel " + std::to_string(m.channel_id) +
                                            ", which the summary does not list");
  }
  for (const auto& m : messages)
    if (!message(m)) break;
  return {};
}

}  // namespace apace::hil::mcap

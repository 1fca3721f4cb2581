#pragma once
// MCAP reader over a file (memory-mapped) or a byte buffer. Every malformed input — truncated,
// corrupted (CRC, lengths, compression), unknown channel, wrong major version — is an Error
// whose message starts with "offset N:" (the byte offset of the offending record or field);
// nothing here aborts, and no length read from the file is trusted before it is checked
// against the bytes that are there.
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "apace/core/error.hpp"
#include "apace/hil/mcap_records.hpp"

namespace apace::hil::mcap {

struct Summary {
  std::vector<Schema> schemas;
  std::vector<Channel> channels;
  std::optional<Statistics> statistics;
  std::vector<ChunkIndex> chunk_indexes;
  std::vector<SummaryOffset> summary_offsets;
};

struct ScanCallbacks {
  std::function<void(const Schema&)> schema;
  std::function<void(const Channel&)> channel;
  // Messages of a chunk are delivered only once the whole chunk checked out; false stops.
  std::function<bool(const MessageView&)> message;
};

// How far a scan got: everything before valid_end is complete records (what recover keeps).
struct ScanProgress {
  std::uint64_t valid_end = 0;
  std::uint64_t chunks = 0;
  std::uint64_t messages = 0;
  bool data_end = false;  // reached the Data End record
  bool footer = false;    // reached the footer and the trailing magic
};

// Upper bound on a chunk's decompressed size (our writer's chunks are a few MiB).
inline constexpr std::uint64_t kMaxChunkBytes = 256ull << 20;

class McapReader {
 public:
  static Result<McapReader> open_file(const std::string& path);
  // A view of caller-owned bytes (kept alive by the caller).
  static Result<McapReader> from_bytes(const std::uint8_t* data, std::size_t size);

  const Header& header() const noexcept { return header_; }
  // CRC checks (chunk, data section, summary) are on by default; the fuzzer turns them off to
  // reach the parsing behind them.
  void set_verify_crcs(bool on) noexcept { verify_crcs_ = on; }
  std::uint64_t size() const noexcept { return size_; }

  // The summary through the footer (CRC-checked when the file has one). An error for a
  // file without summary (e.g. cut off by a crash).
  Result<Summary> read_summary() const;
  // Reads the data section in order, decompressing and CRC-checking every chunk. Returns the
  // first error (progress says how far the valid part reaches).
  Status scan(const ScanCallbacks& callbacks, ScanProgress* progress = nullptr) const;
  // Reads one chunk through its index entry (seek); channels must be known from the summary.
  Status read_chunk(const ChunkIndex& index, const Summary& summary,
                    const std::function<bool(const MessageView&)>& message) const;

 private:
  struct Mapping;
  Status parse_chunk(std::uint64_t offset, std::uint64_t length, std::vector<std::uint8_t>& buffer,
                     std::vector<MessageView>& messages, std::vector<Schema>* schemas,
                     std::vector<Channel>* channels) const;
  std::shared_ptr<Mapping> mapping_;
  const std::uint8_t* data_ = nullptr;
  std::uint64_t size_ = 0;
  std::uint64_t first_record_ = 0;  // after the header record
  Header header_;
  bool verify_crcs_ = true;
};

}  // namespace apace::hil::mcap

#pragma once
// MCAP writer: chunked (zstd / lz4 / none) data section with a message index after every
// chunk, and on close() the summary section (schemas, channels, statistics, chunk indexes),
// the summary offset section and the footer, so readers can seek.
//
// Crash safety: schemas and channels are written to the data section as they are added, and
// every chunk is written whole and flushed to the kernel before the next begins; a process
// killed mid-recording leaves a file whose complete chunks `McapReader::scan` still reads
// (`apace-log recover` rebuilds the summary).
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "apace/core/error.hpp"
#include "apace/hil/mcap_records.hpp"

namespace apace::hil::mcap {

struct WriterOptions {
  Compression compression = Compression::kZstd;
  int zstd_level = 1;                      // fast: the recorder must keep up with camera frames
  std::size_t chunk_size = 4u << 20;       // uncompressed bytes of records per chunk (a larger message gets its own)
  std::string profile = "ros2";
  std::string library = "apace-mcap";
};

struct WriterStats {
  std::uint64_t messages = 0;
  std::uint64_t chunks = 0;
  std::uint64_t uncompressed_bytes = 0;  // chunk records before compression
  std::uint64_t file_bytes = 0;
};

class McapWriter {
 public:
  static Result<McapWriter> open(const std::string& path, const WriterOptions& options = {});
  McapWriter();
  McapWriter(McapWriter&&) noexcept;
  McapWriter& operator=(McapWriter&&) noexcept;
  ~McapWriter();  // closes (errors are lost: call close() to see them)

  // Returns the new id (from 1). Written to the data section at once.
  Result<std::uint16_t> add_schema(const std::string& name, const std::string& encoding, const std::string& data);
  Result<std::uint16_t> add_channel(std::uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                                    const std::vector<std::pair<std::string, std::string>>& metadata = {});
  // Copies the message into the open chunk; writes the chunk when it reaches chunk_size.
  Status write(const MessageView& message);
  // Writes the open chunk now (if any message is in it).
  Status flush();
  // Flushes, writes Data End, the summary, the summary offsets, the footer and the magic.
  Status close();
  bool is_open() const noexcept;
  const WriterStats& stats() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace apace::hil::mcap

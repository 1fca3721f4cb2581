#pragma once
// Chunk compression for MCAP: zstd frames (libzstd) and LZ4 frames (liblz4's lz4frame), the
// formats the MCAP specification names "zstd" and "lz4".
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "apace/hil/mcap_records.hpp"

namespace apace::hil::mcap {

// Reusable compression contexts (one per writer: no per-chunk context allocation).
class Compressor {
 public:
  explicit Compressor(Compression c, int zstd_level = 1);
  ~Compressor();
  Compressor(Compressor&&) noexcept;
  Compressor& operator=(Compressor&&) noexcept;
  // Replaces `out` with the compressed bytes; false with `error` on failure.
  bool compress(const std::uint8_t* in, std::size_t size, std::vector<std::uint8_t>& out, std::string& error);
  Compression kind() const noexcept { return kind_; }

 private:
  struct Contexts;
  Compression kind_;
  int level_;
  std::unique_ptr<Contexts> ctx_;
};

// Decompresses exactly `expected_size` bytes into `out` (resized); false with `error`
// (what went wrong, no offset: the caller knows where the chunk is).
bool decompress(Compression c, const std::uint8_t* in, std::size_t size, std::size_t expected_size,
                std::vector<std::uint8_t>& out, std::string& error);

}  // namespace apace::hil::mcap

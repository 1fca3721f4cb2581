#include "apace/hil/mcap_compression.hpp"

#include <lz4frame.h>
#include <zstd.h>

#include <cstring>

namespace apace::hil::mcap {

struct Compressor::Contexts {
  ZSTD_CCtx* zstd = nullptr;
  LZ4F_cctx* lz4 = nullptr;
  ~Contexts() {
    if (zstd) ZSTD_freeCCtx(zstd);
    if (lz4) LZ4F_freeCompressionContext(lz4);
  }
};

Compressor::Compressor(Compression c, int zstd_level) : kind_(c), level_(zstd_level), ctx_(new Contexts) {
  if (c == Compression::kZstd) ctx_->zstd = ZSTD_createCCtx();
  if (c == Compression::kLz4) LZ4F_createCompressionContext(&ctx_->lz4, LZ4F_VERSION);
}
Compressor::~Compressor() = default;
Compressor::Compressor(Compressor&&) noexcept = default;
Compressor& Compressor::operator=(Compressor&&) noexcept = default;

bool Compressor::compress(const std::uint8_t* in, std::size_t size, std::vector<std::uint8_t>& out,
                          std::string& error) {
  switch (kind_) {
    case Compression::kNone:
      out.assign(in, in + size);
      return true;
    case Compression::kZstd: {
      if (!ctx_->zstd) {
        error = "zstd: no compression context";
        return false;
      }
      out.resize(ZSTD_compressBound(size));
      const std::size_t n = ZSTD_compressCCtx(ctx_->zstd, out.data(), out.size(), in, size, level_);
      if (ZSTD_isError(n)) {
        error = std::string("zstd: ") + ZSTD_getErrorName(n);
        return false;
      }
      out.resize(n);
      return true;
    }
    case Compression::kLz4: {
      if (!ctx_->lz4) {
        error = "lz4: no compression context";
        return false;
      }
      LZ4F_preferences_t prefs{};
      prefs.frameInfo.contentSize = size;  // lets readers check the size
      out.resize(LZ4F_compressBound(size, &prefs) + LZ4F_HEADER_SIZE_MAX + 8);
      std::size_t n = LZ4F_compressBegin(ctx_->lz4, out.data(), out.size(), &prefs);
      if (!LZ4F_isError(n)) {
        const std::size_t body = LZ4F_compressUpdate(ctx_->lz4, out.data() + n, out.size() - n, in, size, nullptr);
        n = LZ4F_isError(body) ? body : n + body;
      }
      if (!LZ4F_isError(n)) {
        const std::size_t end = LZ4F_compressEnd(ctx_->lz4, out.data() + n, out.size() - n, nullptr);
        n = LZ4F_isError(end) ? end : n + end;
      }
      if (LZ4F_isError(n)) {
        error = std::string("lz4: ") + LZ4F_getErrorName(n);
        return false;
      }
      out.resize(n);
      return true;
    }
  }
  error = "unknown compression";
  return false;
}

bool decompress(Compression c, const std::uint8_t* in, std::size_t size, std::size_t expected_size,
                std::vector<std::uint8_t>& out, std::string& error) {
  out.resize(expected_size);
  switch (c) {
    case Compression::kNone:
      if (size != expected_size) {
        error = "uncompressed chunk of " + std::to_string(size) + " bytes, its header says " + std::to_string(expected_size);
        return false;
      }
      if (size) std::memcpy(out.data(), in, size);
      return true;
    case Compression::kZstd: {
      const std::size_t n = ZSTD_decompress(out.data(), out.size(), in, size);
      if (ZSTD_isError(n)) {
        error = std::string("zstd: ") + ZSTD_getErrorName(n);
        return false;
      }
      if (n != expected_size) {
        error = "zstd: " + std::to_string(n) + " bytes decompressed, the chunk header says " + std::to_string(expected_size);
        return false;
      }
      return true;
    }
    case Compression::kLz4: {
      LZ4F_dctx* d = nullptr;
      if (LZ4F_isError(LZ4F_createDecompressionContext(&d, LZ4F_VERSION))) {
        error = "lz4: no decompression context";
        return false;
      }
      std::size_t produced = 0, consumed = 0;
      bool ok = true;
      while (consumed < size) {
        std::size_t dst = out.size() - produced;
        std::size_t src = size - consumed;
        const std::size_t r = LZ4F_decompress(d, out.data() + produced, &dst, in + consumed, &src, nullptr);
        if (LZ4F_isError(r)) {
          error = std::string("lz4: ") + LZ4F_getErrorName(r);
          ok = false;
          break;
        }
        produced += dst;
        consumed += src;
        if (r == 0) break;  // frame complete
        if (src == 0 && dst == 0) {
          error = produced == out.size() ? "lz4: more data than the chunk header says" : "lz4: truncated frame";
          ok = false;
          break;
        }
      }
      LZ4F_freeDecompressionContext(d);
      if (ok && (produced != expected_size || consumed != size)) {
        error = "lz4: " + std::to_string(produced) + " bytes decompressed from " + std::to_string(consumed) + " of " +
                std::to_string(size) + ", the chunk header says " + std::to_string(expected_size);
        ok = false;
      }
      return ok;
    }
  }
  error = "unknown compression";
  return false;
}

}  // namespace apace::hil::mcap

// Feeds arbitrary bytes to the MCAP reader: open, summary, indexed chunk reads and a linear
// scan must return errors, never crash, hang or read out of bounds (ASan + UBSan in the
// fuzz preset). Seeds: hil/fuzz/corpus (small files of our writer, every compression).
#include <cstddef>
#include <cstdint>

#include "apace/hil/mcap_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace apace::hil::mcap;
  auto reader = McapReader::from_bytes(data, size);
  if (!reader) return 0;
  // Half of the inputs (by their last byte) skip the CRC checks, so that mutations inside
  // chunks and the summary reach the record parsers instead of stopping at a CRC mismatch.
  reader->set_verify_crcs((data[size - 1] & 1) == 0);
  volatile std::uint64_t bytes = 0;  // the sum keeps the byte reads from being optimized away
  ScanCallbacks cb;
  cb.message = [&](const MessageView& m) {
    for (std::size_t i = 0; i < m.size; ++i) bytes = bytes + m.data[i];  // touches every byte a view claims
    return true;
  };
  (void)reader->scan(cb);
  if (auto summary = reader->read_summary()) {
    for (const auto& ci : summary->chunk_indexes) (void)reader->read_chunk(ci, *summary, cb.message);
  }
  return 0;
}

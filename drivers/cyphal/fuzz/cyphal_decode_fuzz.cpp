// libFuzzer target for the Cyphal/CAN decoders: the input is read both as candump log text
// (line by line) and as a binary stream of frames (4 bytes ID, 1 byte flags/length, data);
// every parsed frame goes through the reassembler and the message decoders.
// Build: cmake --preset fuzz && cmake --build --preset fuzz   (clang with -fsanitize=fuzzer)
// Run:   mkdir -p build-fuzz/corpus && build-fuzz/bin/cyphal_decode_fuzz -max_total_time=60 \
//          build-fuzz/corpus drivers/cyphal/fuzz/corpus   (new inputs go to the first folder)
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string_view>

#include "apace/cyphal/candump.hpp"
#include "apace/cyphal/messages.hpp"
#include "apace/cyphal/reassembler.hpp"

namespace {

apace::cyphal::Reassembler& reassembler() {
  static apace::cyphal::Reassembler rx = [] {
    apace::cyphal::Reassembler r;
    apace::cyphal::ReassemblerConfig c;
    c.subscriptions = {{apace::cyphal::kHeartbeatSubjectId, 12}, {apace::cyphal::kDefaultSetpointSubjectId, 64}, {0, 300}};
    c.max_sessions = 8;
    if (!r.configure(c)) __builtin_trap();
    return r;
  }();
  return rx;
}

void consume(const apace::cyphal::CanFrame& f) {
  apace::cyphal::Transfer t;
  if (reassembler().accept(f, &t) != apace::cyphal::RxEvent::kTransfer) return;
  if (t.size > 300) __builtin_trap();  // never beyond the largest extent
  apace::cyphal::Heartbeat hb;
  apace::cyphal::SetpointNed sp;
  (void)apace::cyphal::deserialize(t.payload, t.size, &hb);
  (void)apace::cyphal::deserialize(t.payload, t.size, &sp);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // Text: candump lines.
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    apace::cyphal::CandumpRecord r;
    const char* why = nullptr;
    if (apace::cyphal::parse_candump_line(text.substr(start, end - start), &r, &why)) {
      char buf[256];
      if (apace::cyphal::format_candump_line(r.frame, r.iface, buf, sizeof(buf)) == 0) __builtin_trap();
      consume(r.frame);
    } else if (why == nullptr) {
      __builtin_trap();  // a failure always says why
    }
    start = end + 1;
  }
  // Binary: frames.
  std::size_t i = 0;
  std::int64_t t = 0;
  while (i + 5 <= size) {
    apace::cyphal::CanFrame f;
    std::uint32_t id;
    std::memcpy(&id, data + i, 4);
    f.id = id & apace::cyphal::kCanExtIdMask;
    const std::uint8_t b = data[i + 4];
    f.fd = (b & 0x80) != 0;
    f.extended = (b & 0x40) == 0;
    f.len = static_cast<std::uint8_t>(b & 0x3F);
    if (f.len > 64) f.len = 64;
    i += 5;
    const std::size_t n = f.len <= size - i ? f.len : size - i;
    std::memcpy(f.data.data(), data + i, n);
    i += n;
    t += (id >> 29) * 400'000;  // top ID bits move the clock (timeouts)
    f.timestamp_us = t;
    consume(f);
  }
  return 0;
}

// Property test of the Cyphal/CAN reassembler: more than a million random and mutated frames.
//  - never crashes, never exceeds its fixed session table, allocates nothing after configure();
//  - every transfer it accepts from the simulated sources is one that was sent (payload equal
//    up to trailing CAN FD zero padding), except for CRC-16 escapes: a damaged multi-frame
//    transfer passes the transfer CRC with probability 2^-16, which the protocol accepts; the
//    test bounds their number by what that probability allows;
//  - every transfer sent without damage is received.
// Half of the transfers are mutated (a lost frame, a repeated frame, swapped neighbours, a
// flipped payload bit in a multi-frame transfer, a transfer cut short); random frames (random
// ID, length, data and tail byte, a third of them on the subscribed subject) from other
// node-IDs are interleaved.
#include <gtest/gtest.h>

#include <array>
#include <cstring>

#include "apace/core/rng.hpp"
#include "apace/cyphal/messages.hpp"
#include "apace/cyphal/reassembler.hpp"
#include "apace/cyphal/transfer.hpp"
#include "support/alloc_counter.hpp"

namespace cy = apace::cyphal;

namespace {

constexpr std::uint16_t kSubject = 1200;
constexpr int kSources = 8;
constexpr std::size_t kMaxPayload = 150;
constexpr std::uint16_t kExtent = 160;

struct Sent {
  std::array<std::uint8_t, kMaxPayload> data{};
  std::size_t size = 0;
  bool valid = false;
  bool intact = false;
  bool received = false;
};

const std::uint8_t kFdLengths[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};

}  // namespace

TEST(CyphalProperty, MillionRandomAndMutatedFrames) {
  cy::Reassembler rx;
  cy::ReassemblerConfig c;
  c.subscriptions = {{kSubject, kExtent}, {cy::kHeartbeatSubjectId, 12}};
  c.max_sessions = 32;
  ASSERT_TRUE(rx.configure(c).has_value());

  apace::Rng rng(20261214);
  std::array<std::array<Sent, 32>, kSources> sent{};
  std::array<std::uint8_t, kSources> next_tid{};
  std::array<cy::CanFrame, 32> frames{};
  std::array<std::uint8_t, kMaxPayload> payload{};
  std::int64_t now = 1'000'000;
  std::uint64_t total_frames = 0, accepted = 0, wrong = 0, intact_sent = 0, intact_received = 0,
                oversize = 0, garbage = 0, mutated = 0;
  std::size_t max_active = 0;

  auto deliver = [&](const cy::CanFrame& f) {
    cy::Transfer t;
    const cy::RxEvent e = rx.accept(f, &t);
    ++total_frames;
    if (e != cy::RxEvent::kTransfer) return;
    ++accepted;
    if (t.size > kExtent) ++oversize;
    if (t.id.subject_id != kSubject || t.id.anonymous || t.id.source_node_id >= kSources) return;
    Sent& s = sent[t.id.source_node_id][t.transfer_id];
    bool ok = s.valid && t.size >= s.size && std::memcmp(t.payload, s.data.data(), s.size) == 0;
    for (std::size_t i = s.size; ok && i < t.size; ++i) ok = t.payload[i] == 0;
    if (!ok) {
      ++wrong;
      return;
    }
    if (s.intact && !s.received) ++intact_received;
    s.received = true;
  };

  apace::testing::AllocationCounter allocations;
  while (total_frames < 1'100'000) {
    now += 50 + static_cast<std::int64_t>(rng.below(100));
    if (rng.below(10) < 3) {  // a random frame from another node
      cy::CanFrame f;
      f.fd = rng.below(2) == 1;
      f.len = f.fd ? kFdLengths[rng.below(16)] : static_cast<std::uint8_t>(rng.below(9));
      f.id = static_cast<std::uint32_t>(rng.next_u64()) & cy::kCanExtIdMask;
      if (rng.below(3) == 0) f.id = (f.id & ~(0x1FFFu << 8)) | (static_cast<std::uint32_t>(kSubject) << 8);
      f.id = (f.id & ~0x7Fu) | static_cast<std::uint32_t>(64 + rng.below(64));  // node-IDs 64..127
      for (std::uint8_t i = 0; i < f.len; ++i) f.data[i] = static_cast<std::uint8_t>(rng.next_u64());
      f.timestamp_us = now;
      ++garbage;
      deliver(f);
      continue;
    }
    // A transfer from one of the simulated sources.
    const auto src = static_cast<std::uint8_t>(rng.below(kSources));
    const std::uint8_t tid = next_tid[src];
    next_tid[src] = static_cast<std::uint8_t>((tid + 1) % 32);
    const std::size_t size = rng.below(kMaxPayload + 1);
    for (std::size_t i = 0; i < size; ++i) payload[i] = static_cast<std::uint8_t>(rng.next_u64());
    const int mtu = rng.below(2) ? cy::kMtuFd : cy::kMtuClassic;
    const std::size_t n = cy::encode_transfer({4, kSubject, src, false}, tid, payload.data(), size, mtu,
                                              frames.data(), frames.size());
    ASSERT_GT(n, 0u);
    Sent& s = sent[src][tid];
    std::memcpy(s.data.data(), payload.data(), size);
    s.size = size;
    s.valid = true;
    s.received = false;
    s.intact = true;
    std::size_t count = n;
    if (rng.below(2) == 0) {  // mutate half of the transfers
      ++mutated;
      const std::size_t k = rng.below(n);
      switch (rng.below(5)) {
        case 0:  // lose a frame
          for (std::size_t i = k; i + 1 < count; ++i) frames[i] = frames[i + 1];
          --count;
          s.intact = false;
          break;
        case 1:  // repeat a frame right after itself
          if (count < frames.size()) {
            for (std::size_t i = count; i > k; --i) frames[i] = frames[i - 1];
            ++count;
          }
          break;  // still intact: the repetition must be dropped
        case 2:  // swap two neighbours
          if (k + 1 < count) {
            std::swap(frames[k], frames[k + 1]);
            s.intact = false;
          }
          break;
        case 3:  // flip one payload bit of a multi-frame transfer (never the tail byte)
          if (n > 1 && frames[k].len > 1) {
            frames[k].data[rng.below(frames[k].len - 1u)] ^= static_cast<std::uint8_t>(1u << rng.below(8));
            s.intact = false;
          }
          break;
        default:  // cut the transfer short
          if (count > 1) {
            count = 1 + rng.below(count - 1);
            s.intact = false;
          }
          break;
      }
    }
    if (s.intact) ++intact_sent;
    for (std::size_t i = 0; i < count; ++i) {
      now += 20;
      frames[i].timestamp_us = now;
      deliver(frames[i]);
    }
    if (rx.active_sessions() > max_active) max_active = rx.active_sessions();
  }
  const std::size_t allocated = allocations.count();

  const auto& k = rx.counters();
  // CRC-16 escapes: at most what 2^-16 per damaged multi-frame transfer allows (generously).
  const double expected_escapes = static_cast<double>(k.crc_errors + k.unexpected) / 65536.0;
  RecordProperty("frames", std::to_string(total_frames));
  RecordProperty("wrong", std::to_string(wrong));
  EXPECT_GE(total_frames, 1'000'000u);
  EXPECT_EQ(allocated, 0u);
  EXPECT_EQ(oversize, 0u);
  EXPECT_LE(max_active, 32u);
  EXPECT_LE(static_cast<double>(wrong), 2.0 + 4.0 * expected_escapes)
      << "accepted transfers that were never sent: " << wrong;
  EXPECT_EQ(intact_received, intact_sent) << "undamaged transfers lost";
  EXPECT_GT(k.malformed, 1000u);
  EXPECT_GT(k.crc_errors, 1000u);
  EXPECT_GT(k.unexpected, 1000u);
  EXPECT_GT(k.duplicates + k.unexpected, 1000u);
  EXPECT_GT(mutated, 60'000u);
  EXPECT_GT(garbage, 50'000u);
  std::printf("frames %llu accepted %llu wrong %llu intact %llu/%llu malformed %llu crc %llu unexpected %llu "
              "duplicates %llu no_session %llu\n",
              static_cast<unsigned long long>(total_frames), static_cast<unsigned long long>(accepted),
              static_cast<unsigned long long>(wrong), static_cast<unsigned long long>(intact_received),
              static_cast<unsigned long long>(intact_sent), static_cast<unsigned long long>(k.malformed),
              static_cast<unsigned long long>(k.crc_errors), static_cast<unsigned long long>(k.unexpected),
              static_cast<unsigned long long>(k.duplicates), static_cast<unsigned long long>(k.no_session));
}

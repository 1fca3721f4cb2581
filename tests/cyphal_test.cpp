// Cyphal/CAN v1.0 protocol: CRC, CAN ID, tail byte, transfers, reassembly rules, messages,
// candump log lines, frame conversions.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "apace/core/rng.hpp"
#include "apace/cyphal/candump.hpp"
#include "apace/cyphal/crc.hpp"
#include "apace/cyphal/messages.hpp"
#include "apace/cyphal/reassembler.hpp"
#include "apace/cyphal/transfer.hpp"
#include "apace/drivers/frame_conversion.hpp"
#include "support/alloc_counter.hpp"

namespace cy = apace::cyphal;
namespace dr = apace::drivers;

namespace {

std::vector<cy::CanFrame> encode(const std::vector<std::uint8_t>& payload, int mtu, std::uint8_t tid,
                                 std::uint16_t subject = 1200, std::uint8_t src = 5, std::int64_t t0 = 1000) {
  std::vector<cy::CanFrame> frames(64);
  cy::MessageId id{3, subject, src, false};
  const std::size_t n = cy::encode_transfer(id, tid, payload.data(), payload.size(), mtu, frames.data(), frames.size());
  frames.resize(n);
  for (std::size_t i = 0; i < n; ++i) frames[i].timestamp_us = t0 + static_cast<std::int64_t>(i);
  return frames;
}

std::vector<std::uint8_t> bytes(std::size_t n, std::uint8_t seed = 1) {
  std::vector<std::uint8_t> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<std::uint8_t>(seed + 7 * i);
  return v;
}

cy::Reassembler make_rx(std::uint16_t extent = 200) {
  cy::Reassembler rx;
  cy::ReassemblerConfig c;
  c.subscriptions = {{1200, extent}, {cy::kHeartbeatSubjectId, 12}};
  EXPECT_TRUE(rx.configure(c).has_value());
  return rx;
}

// Feeds frames; returns the accepted transfers' payloads.
std::vector<std::vector<std::uint8_t>> feed(cy::Reassembler& rx, const std::vector<cy::CanFrame>& frames,
                                            std::vector<cy::RxEvent>* events = nullptr) {
  std::vector<std::vector<std::uint8_t>> out;
  for (const auto& f : frames) {
    cy::Transfer t;
    const auto e = rx.accept(f, &t);
    if (events) events->push_back(e);
    if (e == cy::RxEvent::kTransfer) out.emplace_back(t.payload, t.payload + t.size);
  }
  return out;
}

// The accepted payload equals the sent one followed only by zero padding.
bool matches(const std::vector<std::uint8_t>& got, const std::vector<std::uint8_t>& sent) {
  if (got.size() < sent.size()) return false;
  if (!std::equal(sent.begin(), sent.end(), got.begin())) return false;
  for (std::size_t i = sent.size(); i < got.size(); ++i) {
    if (got[i] != 0) return false;
  }
  return true;
}

}  // namespace

TEST(CyphalCrc, CheckValueAndResidue) {
  const char* s = "123456789";
  EXPECT_EQ(cy::crc16(reinterpret_cast<const std::uint8_t*>(s), 9), 0x29B1);
  std::uint8_t buf[11];
  std::memcpy(buf, s, 9);
  buf[9] = 0x29;
  buf[10] = 0xB1;
  EXPECT_EQ(cy::crc16(buf, 11), 0);
  EXPECT_EQ(cy::crc16(nullptr, 0), 0xFFFF);
  // Incremental equals one pass.
  const auto a = cy::crc16_add(cy::kCrcInitial, buf, 4);
  EXPECT_EQ(cy::crc16_add(a, buf + 4, 5), 0x29B1);
}

TEST(CyphalCanId, HeartbeatIdOfNode42AtNominalPriority) {
  // priority 4 -> bits 28..26 = 100, bits 22..21 = 11, subject 7509 = 0x1D55, node 42 = 0x2A.
  std::uint32_t id = 0;
  ASSERT_EQ(cy::pack_message_id({4, 7509, 42, false}, &id), cy::IdError::kNone);
  EXPECT_EQ(id, (4u << 26) | (3u << 21) | (7509u << 8) | 42u);
  EXPECT_EQ(id, 0x107D552Au);
}

TEST(CyphalCanId, RoundTripsEveryFieldAndRejectsReservedBits) {
  apace::Rng rng(7);
  for (int i = 0; i < 20000; ++i) {
    cy::MessageId m{static_cast<std::uint8_t>(rng.below(8)), static_cast<std::uint16_t>(rng.below(8192)),
                    static_cast<std::uint8_t>(rng.below(128)), rng.below(2) == 1};
    std::uint32_t id = 0;
    ASSERT_EQ(cy::pack_message_id(m, &id), cy::IdError::kNone);
    ASSERT_LE(id, cy::kCanExtIdMask);
    cy::MessageId back;
    ASSERT_EQ(cy::unpack_message_id(id, &back), cy::IdError::kNone);
    EXPECT_EQ(back.priority, m.priority);
    EXPECT_EQ(back.subject_id, m.subject_id);
    EXPECT_EQ(back.source_node_id, m.source_node_id);
    EXPECT_EQ(back.anonymous, m.anonymous);
    // Bits 22..21 are ignored on reception.
    ASSERT_EQ(cy::unpack_message_id(id & ~(3u << 21), &back), cy::IdError::kNone);
    EXPECT_EQ(back.subject_id, m.subject_id);
    EXPECT_EQ(cy::unpack_message_id(id | (1u << 23), &back), cy::IdError::kReserved23);
    EXPECT_EQ(cy::unpack_message_id(id | (1u << 7), &back), cy::IdError::kReserved7);
    EXPECT_EQ(cy::unpack_message_id(id | (1u << 25), &back), cy::IdError::kService);
  }
  std::uint32_t id;
  EXPECT_EQ(cy::pack_message_id({8, 1, 1, false}, &id), cy::IdError::kOutOfRange);
  EXPECT_EQ(cy::pack_message_id({0, 8192, 1, false}, &id), cy::IdError::kOutOfRange);
  EXPECT_EQ(cy::pack_message_id({0, 1, 128, false}, &id), cy::IdError::kOutOfRange);
  cy::MessageId m;
  EXPECT_EQ(cy::unpack_message_id(1u << 29, &m), cy::IdError::kOutOfRange);
}

TEST(CyphalTransfer, TailByteLayout) {
  EXPECT_EQ(cy::make_tail(true, true, true, 0), 0xE0);
  EXPECT_EQ(cy::make_tail(true, false, true, 31), 0xBF);
  EXPECT_EQ(cy::make_tail(false, false, false, 5), 0x05);
  EXPECT_EQ(cy::make_tail(false, true, true, 33), 0x61);  // transfer-ID modulo 32
}

TEST(CyphalTransfer, FdLengthsAndPadding) {
  EXPECT_EQ(cy::round_up_fd_length(0), 0);
  EXPECT_EQ(cy::round_up_fd_length(8), 8);
  EXPECT_EQ(cy::round_up_fd_length(9), 12);
  EXPECT_EQ(cy::round_up_fd_length(21), 24);
  EXPECT_EQ(cy::round_up_fd_length(25), 32);
  EXPECT_EQ(cy::round_up_fd_length(33), 48);
  EXPECT_EQ(cy::round_up_fd_length(49), 64);
  EXPECT_TRUE(cy::valid_data_length(12, true));
  EXPECT_FALSE(cy::valid_data_length(13, true));
  EXPECT_FALSE(cy::valid_data_length(9, false));
  // 10 bytes over FD: one frame of 12 (10 payload, 1 zero padding, tail).
  const auto f = encode(bytes(10), cy::kMtuFd, 3);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].len, 12);
  EXPECT_EQ(f[0].data[10], 0);
  EXPECT_EQ(f[0].data[11], 0xE3);
}

TEST(CyphalTransfer, ClassicMultiFrameLayoutWithCrcBigEndian) {
  const auto p = bytes(10);
  const auto f = encode(p, cy::kMtuClassic, 9);
  // 10 payload + 2 CRC = 12 bytes, 7 per frame -> 2 frames: 8 and 6 bytes.
  ASSERT_EQ(f.size(), 2u);
  EXPECT_EQ(f[0].len, 8);
  EXPECT_EQ(f[0].data[7], 0xA9);  // start, toggle 1, tid 9
  EXPECT_EQ(f[1].len, 6);
  EXPECT_EQ(f[1].data[5], 0x49);  // end, toggle 0, tid 9
  const std::uint16_t crc = cy::crc16(p.data(), p.size());
  EXPECT_EQ(f[1].data[3], crc >> 8);
  EXPECT_EQ(f[1].data[4], crc & 0xFF);
  EXPECT_FALSE(f[0].fd);
}

TEST(CyphalTransfer, FdMultiFramePadsTheLastFrameBeforeTheCrc) {
  const auto p = bytes(70);
  const auto f = encode(p, cy::kMtuFd, 0);
  // 63 + (7 payload + 2 CRC + tail = 10 -> 12): two zero padding bytes before the CRC.
  ASSERT_EQ(f.size(), 2u);
  EXPECT_EQ(f[0].len, 64);
  EXPECT_EQ(f[1].len, 12);
  std::vector<std::uint8_t> stream(p);
  stream.push_back(0);
  stream.push_back(0);
  const std::uint16_t crc = cy::crc16(stream.data(), stream.size());
  EXPECT_EQ(f[1].data[7], 0);
  EXPECT_EQ(f[1].data[8], 0);
  EXPECT_EQ(f[1].data[9], crc >> 8);
  EXPECT_EQ(f[1].data[10], crc & 0xFF);
  // Receiver: payload plus the padding (it cannot tell padding from payload).
  auto rx = make_rx();
  const auto got = feed(rx, f);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].size(), 72u);
  EXPECT_TRUE(matches(got[0], p));
}

TEST(CyphalTransfer, CrcStraddlingTwoFrames) {
  // 13 bytes classic: 7 + 6 payload + CRC hi | CRC lo -> 3 frames, last has 1 byte + tail.
  const auto p = bytes(13);
  const auto f = encode(p, cy::kMtuClassic, 1);
  ASSERT_EQ(f.size(), 3u);
  EXPECT_EQ(f[2].len, 2);
  auto rx = make_rx();
  const auto got = feed(rx, f);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0], p);
}

TEST(CyphalTransfer, RejectsWhatCannotBeSent) {
  std::vector<cy::CanFrame> frames(4);
  const auto p = bytes(100);
  cy::MessageId anon{4, 100, 3, true};
  EXPECT_EQ(cy::encode_transfer(anon, 0, p.data(), p.size(), cy::kMtuClassic, frames.data(), frames.size()), 0u);
  cy::MessageId ok{4, 100, 3, false};
  EXPECT_EQ(cy::encode_transfer(ok, 0, p.data(), p.size(), cy::kMtuClassic, frames.data(), frames.size()), 0u);
  EXPECT_EQ(cy::encode_transfer(ok, 0, p.data(), p.size(), 16, frames.data(), frames.size()), 0u);
}

TEST(CyphalReassembler, RoundTripsManySizesOnBothMtus) {
  for (int mtu : {cy::kMtuClassic, cy::kMtuFd}) {
    auto rx = make_rx(300);
    std::uint8_t tid = 0;
    for (std::size_t n = 0; n <= 300; n += 1) {
      const auto p = bytes(n, static_cast<std::uint8_t>(n));
      const auto f = encode(p, mtu, tid, 1200, 5, static_cast<std::int64_t>(n) * 10'000);
      tid = static_cast<std::uint8_t>((tid + 1) % 32);
      const auto got = feed(rx, f);
      ASSERT_EQ(got.size(), 1u) << "mtu " << mtu << " size " << n;
      EXPECT_TRUE(matches(got[0], p)) << "mtu " << mtu << " size " << n;
    }
  }
}

TEST(CyphalReassembler, DuplicatedFramesAndTransfersAreDropped) {
  auto rx = make_rx();
  const auto p = bytes(30);
  auto f = encode(p, cy::kMtuClassic, 4);  // 5 frames
  std::vector<cy::CanFrame> dup;
  for (const auto& x : f) {
    dup.push_back(x);
    dup.push_back(x);  // every frame twice (a redundant interface or a retransmission)
  }
  std::vector<cy::RxEvent> ev;
  auto got = feed(rx, dup, &ev);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0], p);
  EXPECT_GE(rx.counters().duplicates + rx.counters().unexpected, 5u);
  // The whole transfer again, within the timeout: a duplicate.
  got = feed(rx, f);
  EXPECT_TRUE(got.empty());
  // The same transfer-ID after the timeout: a new transfer.
  for (auto& x : f) x.timestamp_us += 3'000'000;
  got = feed(rx, f);
  EXPECT_EQ(got.size(), 1u);
}

TEST(CyphalReassembler, LostOrReorderedFramesNeverYieldATransfer) {
  const auto p = bytes(40);
  const auto f = encode(p, cy::kMtuClassic, 7);  // 6 frames
  ASSERT_EQ(f.size(), 6u);
  for (std::size_t lost = 0; lost < f.size(); ++lost) {
    auto rx = make_rx();
    auto g = f;
    g.erase(g.begin() + static_cast<long>(lost));
    EXPECT_TRUE(feed(rx, g).empty()) << "lost frame " << lost;
  }
  for (std::size_t i = 0; i + 1 < f.size(); ++i) {
    auto rx = make_rx();
    auto g = f;
    std::swap(g[i], g[i + 1]);
    EXPECT_TRUE(feed(rx, g).empty()) << "swapped " << i;
  }
  // After a broken transfer the next one is received.
  auto rx = make_rx();
  auto g = f;
  g.erase(g.begin() + 2);
  auto next = encode(p, cy::kMtuClassic, 8, 1200, 5, 5000);
  g.insert(g.end(), next.begin(), next.end());
  const auto got = feed(rx, g);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0], p);
}

TEST(CyphalReassembler, InterleavedSourcesKeepTheirOwnState) {
  auto rx = make_rx();
  const auto a = bytes(30, 1), b = bytes(30, 2);
  const auto fa = encode(a, cy::kMtuClassic, 1, 1200, 10);
  const auto fb = encode(b, cy::kMtuClassic, 1, 1200, 11);
  std::vector<cy::CanFrame> mix;
  for (std::size_t i = 0; i < fa.size(); ++i) {
    mix.push_back(fb[i]);
    mix.push_back(fa[i]);
  }
  const auto got = feed(rx, mix);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0], b);
  EXPECT_EQ(got[1], a);
}

TEST(CyphalReassembler, ToggleErrorsWrongCrcAndMalformedTails) {
  const auto p = bytes(20);
  const auto f = encode(p, cy::kMtuClassic, 2);  // 4 frames
  {
    auto rx = make_rx();
    auto g = f;
    g[2].data[g[2].len - 1] ^= cy::kTailToggle;
    EXPECT_TRUE(feed(rx, g).empty());
    EXPECT_GE(rx.counters().unexpected, 1u);
  }
  {
    auto rx = make_rx();
    auto g = f;
    g[1].data[3] ^= 0x10;  // one payload bit
    EXPECT_TRUE(feed(rx, g).empty());
    EXPECT_EQ(rx.counters().crc_errors, 1u);
  }
  {
    auto rx = make_rx();
    auto g = f;
    g.back().data[g.back().len - 2] ^= 0x01;  // CRC byte
    EXPECT_TRUE(feed(rx, g).empty());
    EXPECT_EQ(rx.counters().crc_errors, 1u);
  }
  {
    auto rx = make_rx();
    auto g = f;
    g[0].data[g[0].len - 1] &= static_cast<std::uint8_t>(~cy::kTailToggle);  // start with toggle 0 (v0)
    EXPECT_TRUE(feed(rx, g).empty());
    EXPECT_GE(rx.counters().malformed, 1u);
  }
  {
    auto rx = make_rx();
    auto g = f;
    g[1].len = 5;  // short non-last frame
    g[1].data[4] = f[1].data[7];
    EXPECT_TRUE(feed(rx, g).empty());
    EXPECT_GE(rx.counters().malformed, 1u);
  }
  {
    auto rx = make_rx();
    cy::CanFrame e;
    e.len = 0;
    cy::Transfer t;
    EXPECT_EQ(rx.accept(e, &t), cy::RxEvent::kMalformed);
    e = f[0];
    e.extended = false;
    EXPECT_EQ(rx.accept(e, &t), cy::RxEvent::kMalformed);
    e = f[0];
    e.id |= 1u << 23;
    EXPECT_EQ(rx.accept(e, &t), cy::RxEvent::kMalformed);
    e = f[0];
    e.id |= 1u << 24;  // anonymous multi-frame
    EXPECT_EQ(rx.accept(e, &t), cy::RxEvent::kMalformed);
  }
}

TEST(CyphalReassembler, TransferIdWrapsAndTimeoutAbandonsATransfer) {
  auto rx = make_rx();
  const auto p = bytes(20);
  int received = 0;
  for (int k = 0; k < 70; ++k) {  // transfer-IDs 0..31, 0..31, 0..5 at 10 ms
    received += static_cast<int>(feed(rx, encode(p, cy::kMtuClassic, static_cast<std::uint8_t>(k % 32), 1200, 5,
                                                 10'000 * k)).size());
  }
  EXPECT_EQ(received, 70);
  // A transfer whose frames arrive after the timeout is dropped; the next start is received.
  auto rx2 = make_rx();
  auto f = encode(p, cy::kMtuClassic, 3, 1200, 5, 0);
  for (std::size_t i = 1; i < f.size(); ++i) f[i].timestamp_us = 2'500'000;
  EXPECT_TRUE(feed(rx2, f).empty());
  EXPECT_GE(rx2.counters().unexpected, 1u);
  EXPECT_EQ(feed(rx2, encode(p, cy::kMtuClassic, 3, 1200, 5, 2'600'000)).size(), 1u);
}

TEST(CyphalReassembler, TruncatesBeyondExtentButStillChecksTheCrc) {
  auto rx = make_rx(16);
  const auto p = bytes(40);
  auto got = feed(rx, encode(p, cy::kMtuClassic, 1));
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0], std::vector<std::uint8_t>(p.begin(), p.begin() + 16));
  auto f = encode(p, cy::kMtuClassic, 2, 1200, 5, 100'000);
  f[5].data[0] ^= 1;  // beyond the extent
  EXPECT_TRUE(feed(rx, f).empty());
  EXPECT_EQ(rx.counters().crc_errors, 1u);
}

TEST(CyphalReassembler, SessionTableIsBoundedAndReusesIdleSessions) {
  cy::Reassembler rx;
  cy::ReassemblerConfig c;
  c.subscriptions = {{1200, 64}};
  c.max_sessions = 4;
  ASSERT_TRUE(rx.configure(c).has_value());
  const auto p = bytes(20);
  for (std::uint8_t src = 0; src < 4; ++src) EXPECT_EQ(feed(rx, encode(p, cy::kMtuClassic, 0, 1200, src, 0)).size(), 1u);
  EXPECT_EQ(rx.active_sessions(), 4u);
  // A fifth source while the others are within the timeout: no session.
  EXPECT_TRUE(feed(rx, encode(p, cy::kMtuClassic, 0, 1200, 9, 100)).empty());
  EXPECT_GE(rx.counters().no_session, 1u);
  // Later the idle sessions are reused.
  EXPECT_EQ(feed(rx, encode(p, cy::kMtuClassic, 0, 1200, 9, 5'000'000)).size(), 1u);
  EXPECT_EQ(rx.active_sessions(), 4u);
}

TEST(CyphalReassembler, ConfigureValidatesAndAcceptNeverAllocates) {
  cy::Reassembler rx;
  cy::Transfer t;
  EXPECT_EQ(rx.accept(cy::CanFrame{}, &t), cy::RxEvent::kNotConfigured);
  cy::ReassemblerConfig c;
  c.subscriptions = {{9000, 8}};
  EXPECT_FALSE(rx.configure(c).has_value());
  c.subscriptions = {{5, 8}, {5, 8}};
  EXPECT_FALSE(rx.configure(c).has_value());
  auto ok = make_rx();
  std::vector<std::vector<cy::CanFrame>> all;
  for (int k = 0; k < 100; ++k) all.push_back(encode(bytes(static_cast<std::size_t>(k)), k % 2 ? 8 : 64,
                                                     static_cast<std::uint8_t>(k % 32), 1200, 5, k * 10'000));
  apace::testing::AllocationCounter counter;
  int n = 0;
  for (const auto& f : all) {
    for (const auto& x : f) n += ok.accept(x, &t) == cy::RxEvent::kTransfer;
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(n, 100);
}

TEST(CyphalMessages, HeartbeatByteForByte) {
  cy::Heartbeat hb;
  hb.uptime_s = 0x12345678;
  hb.health = cy::Health::kCaution;
  hb.mode = cy::Mode::kMaintenance;
  hb.vendor_specific_status_code = 0xAB;
  std::uint8_t b[12] = {};
  ASSERT_EQ(cy::serialize(hb, b, sizeof(b)), 7u);
  const std::uint8_t want[7] = {0x78, 0x56, 0x34, 0x12, 0x02, 0x02, 0xAB};
  EXPECT_EQ(std::memcmp(b, want, 7), 0);
  // A heartbeat is a single frame on Classic CAN: 7 bytes + tail.
  const auto f = encode(std::vector<std::uint8_t>(b, b + 7), cy::kMtuClassic, 0, cy::kHeartbeatSubjectId, 42);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].len, 8);
  cy::Heartbeat back;
  ASSERT_TRUE(cy::deserialize(b, 7, &back));
  EXPECT_EQ(back.uptime_s, hb.uptime_s);
  EXPECT_EQ(back.health, hb.health);
  EXPECT_EQ(back.mode, hb.mode);
  EXPECT_EQ(back.vendor_specific_status_code, 0xAB);
  EXPECT_FALSE(cy::deserialize(b, 6, &back));
  EXPECT_EQ(cy::serialize(hb, b, 6), 0u);
}

TEST(CyphalMessages, TimeSynchronizationIsA56BitLittleEndianTimestamp) {
  cy::TimeSync ts;
  ts.previous_transmission_timestamp_us = 0x00A1B2C3D4E5F607ull;
  std::uint8_t b[8] = {};
  ASSERT_EQ(cy::serialize(ts, b, sizeof(b)), 7u);
  const std::uint8_t want[7] = {0x07, 0xF6, 0xE5, 0xD4, 0xC3, 0xB2, 0xA1};
  EXPECT_EQ(std::memcmp(b, want, 7), 0);
  cy::TimeSync back;
  ASSERT_TRUE(cy::deserialize(b, 7, &back));
  EXPECT_EQ(back.previous_transmission_timestamp_us, ts.previous_transmission_timestamp_us);
  ts.previous_transmission_timestamp_us = 0xFF00000000000001ull;  // truncated to 56 bits
  ASSERT_EQ(cy::serialize(ts, b, sizeof(b)), 7u);
  ASSERT_TRUE(cy::deserialize(b, 7, &back));
  EXPECT_EQ(back.previous_transmission_timestamp_us, 1u);
  EXPECT_FALSE(cy::deserialize(b, 6, &back));
}

TEST(CyphalMessages, SetpointLayoutMatchesTheReadmeTable) {
  cy::SetpointNed s;
  s.timestamp_us = 0x0102030405060708ull;
  s.position_ned_m = {1.0f, -2.0f, 0.5f};
  s.velocity_ned_mps = {0.25f, 0, 0};
  s.acceleration_ned_mps2 = {0, 0, -9.75f};
  s.yaw_ned_rad = 1.5f;
  s.yaw_rate_ned_radps = -0.125f;
  s.sequence = 77;
  std::uint8_t b[64] = {};
  ASSERT_EQ(cy::serialize(s, b, sizeof(b)), 56u);
  EXPECT_EQ(b[0], 0x08);
  EXPECT_EQ(b[7], 0x01);
  float f;
  std::memcpy(&f, b + 8, 4);  // little-endian host
  EXPECT_EQ(f, 1.0f);
  std::memcpy(&f, b + 12, 4);
  EXPECT_EQ(f, -2.0f);
  std::memcpy(&f, b + 20, 4);
  EXPECT_EQ(f, 0.25f);
  std::memcpy(&f, b + 40, 4);
  EXPECT_EQ(f, -9.75f);
  std::memcpy(&f, b + 44, 4);
  EXPECT_EQ(f, 1.5f);
  std::memcpy(&f, b + 48, 4);
  EXPECT_EQ(f, -0.125f);
  EXPECT_EQ(b[52], 77);
  cy::SetpointNed back;
  ASSERT_TRUE(cy::deserialize(b, 56, &back));
  EXPECT_EQ(back.timestamp_us, s.timestamp_us);
  EXPECT_EQ(back.position_ned_m, s.position_ned_m);
  EXPECT_EQ(back.sequence, 77u);
  EXPECT_FALSE(cy::deserialize(b, 55, &back));
  // One CAN FD frame (56 + tail -> 64), nine Classic CAN frames.
  EXPECT_EQ(cy::frames_needed(56, cy::kMtuFd), 1u);
  EXPECT_EQ(cy::frames_needed(56, cy::kMtuClassic), 9u);
}

TEST(CyphalCandump, ParsesAndFormatsClassicAndFd) {
  cy::CandumpRecord r;
  const char* why = "";
  ASSERT_TRUE(cy::parse_candump_line("(1702500000.123456) can0 1A0B0C7D##0112233", &r, &why)) << why;
  EXPECT_EQ(r.frame.timestamp_us, 1702500000123456LL);
  EXPECT_STREQ(r.iface, "can0");
  EXPECT_EQ(r.frame.id, 0x1A0B0C7Du);
  EXPECT_TRUE(r.frame.extended);
  EXPECT_TRUE(r.frame.fd);
  EXPECT_FALSE(r.frame.brs);
  ASSERT_EQ(r.frame.len, 3);
  EXPECT_EQ(r.frame.data[0], 0x11);
  EXPECT_EQ(r.frame.data[2], 0x33);
  char buf[256];
  ASSERT_GT(cy::format_candump_line(r.frame, "can0", buf, sizeof(buf)), 0u);
  EXPECT_STREQ(buf, "(1702500000.123456) can0 1A0B0C7D##0112233");
  ASSERT_TRUE(cy::parse_candump_line("(0.000001) vcan1 123#DEADBEEF", &r, &why)) << why;
  EXPECT_FALSE(r.frame.extended);
  EXPECT_FALSE(r.frame.fd);
  EXPECT_EQ(r.frame.len, 4);
  ASSERT_GT(cy::format_candump_line(r.frame, "vcan1", buf, sizeof(buf)), 0u);
  EXPECT_STREQ(buf, "(0.000001) vcan1 123#DEADBEEF");
  ASSERT_TRUE(cy::parse_candump_line("(1.000000) can0 107D552A##1", &r, &why));  // empty FD frame, BRS
  EXPECT_TRUE(r.frame.brs);
  EXPECT_EQ(r.frame.len, 0);
  for (const char* bad : {"", "1.0 can0 123#00", "(1.00000) can0 123#00", "(1.000000) can0", "(1.000000) can0 12#00",
                          "(1.000000) can0 123#0", "(1.000000) can0 123#0011223344556677AA", "(1.000000) can0 123#R",
                          "(1.000000) can0 1A0B0C7D##0112233445566778899", "(1.000000) can0 1A0B0C7D##9", "(1.000000) can0 123#zz",
                          "(1.000000) can0 3A0B0C7D#00"}) {
    EXPECT_FALSE(cy::parse_candump_line(bad, &r, &why)) << bad;
    EXPECT_GT(std::strlen(why), 5u) << bad;
  }
}

TEST(FrameConversion, EnuNedFluFrd) {
  const dr::Vec3 east_north_up{1.0, 2.0, 3.0};
  EXPECT_EQ(dr::enu_to_ned(east_north_up), (dr::Vec3{2.0, 1.0, -3.0}));
  EXPECT_EQ(dr::ned_to_enu(dr::enu_to_ned(east_north_up)), east_north_up);
  EXPECT_EQ(dr::flu_to_frd({1.0, 2.0, 3.0}), (dr::Vec3{1.0, -2.0, -3.0}));
  EXPECT_EQ(dr::frd_to_flu(dr::flu_to_frd({1.0, 2.0, 3.0})), (dr::Vec3{1.0, 2.0, 3.0}));
  // Facing east: ENU yaw 0, NED yaw +90 deg; facing north: ENU 90 deg, NED 0; west: NED -90.
  EXPECT_NEAR(dr::yaw_enu_to_ned(0.0), M_PI / 2, 1e-12);
  EXPECT_NEAR(dr::yaw_enu_to_ned(M_PI / 2), 0.0, 1e-12);
  EXPECT_NEAR(dr::yaw_enu_to_ned(M_PI), -M_PI / 2, 1e-12);
  EXPECT_NEAR(std::abs(dr::yaw_enu_to_ned(-M_PI / 2)), M_PI, 1e-12);
  apace::Rng rng(3);
  for (int i = 0; i < 1000; ++i) {
    const double y = rng.uniform(-10, 10);
    EXPECT_NEAR(std::sin(dr::yaw_ned_to_enu(dr::yaw_enu_to_ned(y))), std::sin(y), 1e-9);
    EXPECT_NEAR(std::cos(dr::yaw_ned_to_enu(dr::yaw_enu_to_ned(y))), std::cos(y), 1e-9);
    const double w = dr::yaw_enu_to_ned(y);
    EXPECT_GT(w, -M_PI - 1e-12);
    EXPECT_LE(w, M_PI + 1e-12);
  }
  EXPECT_EQ(dr::yaw_rate_enu_to_ned(0.3), -0.3);
  // A heading vector agrees with the converted position vector: yaw psi in ENU points along
  // (cos, sin, 0) ENU; converted it is (sin, cos, 0) NED = (cos, sin) of the NED yaw.
  for (double psi : {0.1, 1.0, 2.5, -2.0}) {
    const auto d = dr::enu_to_ned({std::cos(psi), std::sin(psi), 0.0});
    const double yn = dr::yaw_enu_to_ned(psi);
    EXPECT_NEAR(d[0], std::cos(yn), 1e-12);
    EXPECT_NEAR(d[1], std::sin(yn), 1e-12);
  }
}

// MCAP writer and reader (hil/mcap_*): round trips under every compression, the summary and
// chunk indexes, and clean errors (with byte offsets) for truncated, corrupted and
// wrong-version files.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "apace/hil/mcap_reader.hpp"
#include "apace/hil/mcap_writer.hpp"

namespace {
using namespace apace::hil::mcap;
using apace::Status;

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("apace_mcap_" + std::to_string(getpid()) + "_" + name)).string();
}
std::vector<std::uint8_t> read_file(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

struct Written {
  std::uint16_t channel;
  std::uint32_t seq;
  std::uint64_t log, pub;
  std::vector<std::uint8_t> data;
};

// Two channels, messages of varied sizes (some larger than a chunk), several chunks.
std::vector<Written> write_sample(const std::string& path, Compression c, std::size_t chunk_size = 4096) {
  WriterOptions o;
  o.compression = c;
  o.chunk_size = chunk_size;
  auto w = McapWriter::open(path, o);
  EXPECT_TRUE(w) << (w ? "" : w.error().message);
  auto s1 = w->add_schema("test/msg/A", "ros2msg", "uint32 a\n");
  auto s2 = w->add_schema("test/msg/B", "ros2msg", "uint8[] b\n");
  auto c1 = w->add_channel(*s1, "/a", "cdr", {{"k", "v"}});
  auto c2 = w->add_channel(*s2, "/b", "cdr");
  EXPECT_TRUE(s1 && s2 && c1 && c2);
  std::vector<Written> out;
  std::mt19937 rng(7);
  for (std::uint32_t i = 0; i < 200; ++i) {
    Written m{i % 3 == 0 ? *c2 : *c1, i + 1, 1'000'000'000ull + i * 10'000'000ull, 999'000'000ull + i * 10'000'000ull, {}};
    const std::size_t n = (i % 50 == 0) ? 9000 : (rng() % 300);
    for (std::size_t k = 0; k < n; ++k) m.data.push_back(static_cast<std::uint8_t>(i % 7 == 0 ? rng() : k));
    EXPECT_TRUE(w->write({m.channel, m.seq, m.log, m.pub, m.data.data(), m.data.size()}));
    out.push_back(std::move(m));
  }
  EXPECT_TRUE(w->close());
  return out;
}

std::vector<Written> scan_all(const McapReader& r, Status* st = nullptr, ScanProgress* p = nullptr) {
  std::vector<Written> got;
  ScanCallbacks cb;
  cb.message = [&](const MessageView& m) {
    got.push_back({m.channel_id, m.sequence, m.log_time_ns, m.publish_time_ns, {m.data, m.data + m.size}});
    return true;
  };
  auto s = r.scan(cb, p);
  if (st) {
    *st = s;
  } else {
    EXPECT_TRUE(s) << s.error().message;
  }
  return got;
}

void expect_same(const std::vector<Written>& a, const std::vector<Written>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].channel, b[i].channel) << i;
    EXPECT_EQ(a[i].seq, b[i].seq) << i;
    EXPECT_EQ(a[i].log, b[i].log) << i;
    EXPECT_EQ(a[i].pub, b[i].pub) << i;
    EXPECT_EQ(a[i].data, b[i].data) << i;
  }
}

class McapCompression : public ::testing::TestWithParam<Compression> {};

TEST_P(McapCompression, RoundTripAndSummary) {
  const auto path = temp_path("rt_" + std::string(compression_name(GetParam())) + ".mcap");
  const auto written = write_sample(path, GetParam());
  auto r = McapReader::open_file(path);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->header().profile, "ros2");
  expect_same(scan_all(*r), written);

  auto s = r->read_summary();
  ASSERT_TRUE(s) << s.error().message;
  ASSERT_EQ(s->schemas.size(), 2u);
  EXPECT_EQ(s->schemas[0].name, "test/msg/A");
  EXPECT_EQ(s->schemas[1].data, "uint8[] b\n");
  ASSERT_EQ(s->channels.size(), 2u);
  EXPECT_EQ(s->channels[0].topic, "/a");
  ASSERT_EQ(s->channels[0].metadata.size(), 1u);
  EXPECT_EQ(s->channels[0].metadata[0].second, "v");
  ASSERT_TRUE(s->statistics);
  EXPECT_EQ(s->statistics->message_count, written.size());
  EXPECT_EQ(s->statistics->channel_count, 2u);
  EXPECT_EQ(s->statistics->message_start_time, written.front().log);
  EXPECT_EQ(s->statistics->message_end_time, written.back().log);
  std::uint64_t per_channel = 0;
  for (const auto& [id, n] : s->statistics->channel_message_counts) per_channel += n;
  EXPECT_EQ(per_channel, written.size());
  EXPECT_GT(s->chunk_indexes.size(), 3u);
  EXPECT_EQ(s->statistics->chunk_count, s->chunk_indexes.size());
  EXPECT_EQ(s->summary_offsets.size(), 4u);  // schemas, channels, statistics, chunk indexes
  // Every chunk read through its index (seek) yields the messages in its time range, all of them.
  std::vector<Written> indexed;
  for (const auto& ci : s->chunk_indexes) {
    EXPECT_EQ(ci.compression, compression_name(GetParam()));
    auto st = r->read_chunk(ci, *s, [&](const MessageView& m) {
      EXPECT_GE(m.log_time_ns, ci.message_start_time);
      EXPECT_LE(m.log_time_ns, ci.message_end_time);
      indexed.push_back({m.channel_id, m.sequence, m.log_time_ns, m.publish_time_ns, {m.data, m.data + m.size}});
      return true;
    });
    EXPECT_TRUE(st) << st.error().message;
  }
  expect_same(indexed, written);
  // Message index records right after each chunk: offsets into the uncompressed records.
  const auto bytes = read_file(path);
  for (const auto& ci : s->chunk_indexes) {
    std::uint64_t expected_at = ci.chunk_start_offset + ci.chunk_length;
    for (const auto& [channel, off] : ci.message_index_offsets) {
      ASSERT_LT(off, bytes.size());
      EXPECT_EQ(off, expected_at);
      EXPECT_EQ(bytes[off], static_cast<std::uint8_t>(Opcode::kMessageIndex));
      std::uint64_t len = 0;
      for (int i = 0; i < 8; ++i) len |= std::uint64_t{bytes[off + 1 + i]} << (8 * i);
      EXPECT_EQ(bytes[off + 9] | (bytes[off + 10] << 8), channel);
      expected_at = off + 9 + len;
    }
    EXPECT_EQ(expected_at, ci.chunk_start_offset + ci.chunk_length + ci.message_index_length);
  }
  std::filesystem::remove(path);
}
INSTANTIATE_TEST_SUITE_P(All, McapCompression, ::testing::Values(Compression::kNone, Compression::kZstd, Compression::kLz4),
                         [](const auto& p) { return p.param == Compression::kNone ? std::string("none")
                                                                                  : std::string(compression_name(p.param)); });

TEST(Mcap, EmptyFileIsValid) {
  const auto path = temp_path("empty.mcap");
  {
    auto w = McapWriter::open(path);
    ASSERT_TRUE(w);
    ASSERT_TRUE(w->close());
  }
  auto r = McapReader::open_file(path);
  ASSERT_TRUE(r);
  EXPECT_TRUE(scan_all(*r).empty());
  auto s = r->read_summary();
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(s->statistics->message_count, 0u);
  std::filesystem::remove(path);
}

TEST(Mcap, WriterRejectsUnknownIds) {
  const auto path = temp_path("ids.mcap");
  auto w = McapWriter::open(path);
  ASSERT_TRUE(w);
  EXPECT_FALSE(w->add_channel(3, "/x", "cdr"));
  const std::uint8_t b = 1;
  EXPECT_FALSE(w->write({5, 1, 0, 0, &b, 1}));
  ASSERT_TRUE(w->close());
  EXPECT_FALSE(w->close());
  std::filesystem::remove(path);
}

// Cut at every position: never a crash; a clean error with an offset (or, for a cut inside the
// summary, a valid data section). The messages of complete chunks are always delivered.
TEST(Mcap, TruncatedFilesGiveErrorsWithOffsets) {
  const auto path = temp_path("trunc.mcap");
  const auto written = write_sample(path, Compression::kZstd, 2048);
  const auto full = read_file(path);
  auto r0 = McapReader::open_file(path);
  ASSERT_TRUE(r0);
  auto summary = r0->read_summary();
  ASSERT_TRUE(summary);
  for (std::size_t cut = 0; cut < full.size(); cut += (cut < 64 ? 1 : 37)) {
    auto r = McapReader::from_bytes(full.data(), cut);
    if (!r) {
      EXPECT_NE(r.error().message.find("offset "), std::string::npos) << r.error().message;
      continue;
    }
    EXPECT_FALSE(r->read_summary()) << "cut at " << cut;
    Status st;
    ScanProgress p;
    const auto got = scan_all(*r, &st, &p);
    std::size_t complete = 0;  // messages in chunks that end before the cut
    for (const auto& ci : summary->chunk_indexes)
      if (ci.chunk_start_offset + ci.chunk_length <= cut) {
        EXPECT_TRUE(r->read_chunk(ci, *summary, [&](const MessageView&) { return ++complete, true; }));
      }
    if (!st) {
      EXPECT_EQ(st.error().message.rfind("offset ", 0), 0u) << st.error().message;
      EXPECT_EQ(got.size(), complete) << "cut at " << cut;
      EXPECT_LE(p.valid_end, cut);
    } else {
      EXPECT_EQ(got.size(), written.size()) << "cut at " << cut;  // only the summary was cut
    }
  }
  std::filesystem::remove(path);
}

TEST(Mcap, CorruptedChunkIsDetectedByCrc) {
  const auto path = temp_path("crc.mcap");
  write_sample(path, Compression::kNone);
  auto bytes = read_file(path);
  auto r = McapReader::from_bytes(bytes.data(), bytes.size());
  ASSERT_TRUE(r);
  auto s = r->read_summary();
  ASSERT_TRUE(s);
  const auto& ci = s->chunk_indexes.at(1);
  bytes[ci.chunk_start_offset + ci.chunk_length - 3] ^= 0x40;  // inside the stored records
  auto r2 = McapReader::from_bytes(bytes.data(), bytes.size());
  ASSERT_TRUE(r2);
  Status st;
  scan_all(*r2, &st);
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().message.find("offset " + std::to_string(ci.chunk_start_offset) + ": Chunk: CRC mismatch"),
            std::string::npos)
      << st.error().message;
  std::filesystem::remove(path);
}

TEST(Mcap, WrongVersionAndMagic) {
  const auto path = temp_path("ver.mcap");
  write_sample(path, Compression::kLz4);
  auto bytes = read_file(path);
  bytes[5] = '1';
  auto r = McapReader::from_bytes(bytes.data(), bytes.size());
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, "offset 5: MCAP major version '1' is not supported (this reader reads version '0')");
  bytes[1] = 'X';
  r = McapReader::from_bytes(bytes.data(), bytes.size());
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("not an MCAP file"), std::string::npos);
  auto missing = McapReader::open_file(temp_path("does_not_exist.mcap"));
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("cannot open"), std::string::npos);
  std::filesystem::remove(path);
}

// Random byte flips and length-field damage: every outcome is a value (error or data), and a
// damaged summary is caught by its CRC.
TEST(Mcap, MutatedFilesNeverCrash) {
  const auto path = temp_path("mut.mcap");
  write_sample(path, Compression::kZstd, 1024);
  const auto full = read_file(path);
  std::mt19937 rng(42);
  int errors = 0;
  for (int trial = 0; trial < 400; ++trial) {
    auto b = full;
    const int flips = 1 + static_cast<int>(rng() % 4);
    for (int f = 0; f < flips; ++f) {
      const std::size_t at = rng() % b.size();
      b[at] = (trial % 2) ? static_cast<std::uint8_t>(rng()) : static_cast<std::uint8_t>(0xFF);
    }
    auto r = McapReader::from_bytes(b.data(), b.size());
    if (!r) {
      ++errors;
      EXPECT_NE(r.error().message.find("offset "), std::string::npos);
      continue;
    }
    Status st;
    scan_all(*r, &st);
    auto s = r->read_summary();
    if (!st) {
      ++errors;
      EXPECT_EQ(st.error().message.rfind("offset ", 0), 0u) << st.error().message;
    }
    if (!s) {
      EXPECT_EQ(s.error().message.rfind("offset ", 0), 0u) << s.error().message;
    }
  }
  EXPECT_GT(errors, 300);  // CRCs catch nearly every change
  // The same without CRC checks: the record parsers themselves meet the damage.
  for (int trial = 0; trial < 400; ++trial) {
    auto b = full;
    for (int f = 0; f < 3; ++f) b[rng() % b.size()] = static_cast<std::uint8_t>(rng());
    auto r = McapReader::from_bytes(b.data(), b.size());
    if (!r) continue;
    r->set_verify_crcs(false);
    Status st;
    scan_all(*r, &st);
    if (!st) {
      EXPECT_EQ(st.error().message.rfind("offset ", 0), 0u) << st.error().message;
    }
    if (auto s = r->read_summary()) {
      for (const auto& ci : s->chunk_indexes) (void)r->read_chunk(ci, *s, [](const MessageView&) { return true; });
    }
  }
  std::filesystem::remove(path);
}

}  // namespace

// The ROS 2 side of the MCAP logs (hil/log_*): generated ros2msg schemas, CDR of every
// message type through Cyclone, round trips through the writer and reader, the apace-log
// commands (info, export-csv, recover) and the reference reader @mcap/core (with Foxglove's
// ros2msg/CDR decoders) reading our files, zstd and lz4.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "apace/hil/log_tools.hpp"
#include "apace/hil/log_topics.hpp"
#include "apace/hil/mcap_reader.hpp"
#include "apace/hil/mcap_writer.hpp"
#include "apace/rt/messages.hpp"
#include "mcap_reference_reader.hpp"

namespace {
using namespace apace;
using namespace apace::hil;

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("apace_mcaplog_" + std::to_string(getpid()) + "_" + name)).string();
}
std::string read_text(const std::string& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// A sample of topic `t` with every byte random (seeded), then made valid CDR (booleans 0/1)
// and given a recognisable header.
std::vector<std::max_align_t> random_sample(const LogTopic& t, std::uint32_t seed, std::uint64_t seq) {
  std::vector<std::max_align_t> buf((t.sample_size() + sizeof(std::max_align_t) - 1) / sizeof(std::max_align_t));
  auto* b = reinterpret_cast<std::uint8_t*>(buf.data());
  std::mt19937 rng(seed);
  for (std::size_t i = 0; i < t.sample_size(); ++i) b[i] = static_cast<std::uint8_t>(rng());
  if (t.type == "Goal") reinterpret_cast<rt::msg::Goal*>(b)->has_yaw = (seed & 1) != 0;
  auto& h = *reinterpret_cast<rt::msg::Header*>(b);
  h.version = rt::msg::kVersion;
  h.frame = static_cast<std::uint8_t>(seed % 3);
  h.seq = seq;
  h.stamp_ns = 1'000'000'000ull * seq + seed;
  return buf;
}

std::vector<std::uint8_t> cdr_of(const LogTopic& t, const void* sample) {
  CdrWriter w;
  const auto s = w.serialize(t, sample);
  return {s.begin(), s.end()};
}

TEST(McapLog, EveryTopicHasAGeneratedRos2Schema) {
  ASSERT_EQ(log_topics().size(), 8u);
  for (const auto& t : log_topics()) {
    const std::string text(ros2_schema_text(t));
    const std::string msg = read_text(std::string(APACE_SOURCE_DIR) + "/rt/msg/ros2/" + std::string(t.type) + ".msg");
    ASSERT_FALSE(msg.empty()) << t.type;
    EXPECT_EQ(text.substr(0, msg.size()), msg) << t.type << ": the schema starts with the type's own .msg text";
    const std::string rule = std::string(80, '=') + "\nMSG: apace_msgs/";
    const bool uses_header = msg.find("\napace_msgs/Header header") != std::string::npos;
    EXPECT_EQ(text.find(rule + "Header\n") != std::string::npos, uses_header) << t.type;
    EXPECT_EQ(text.find(rule + std::string(t.type) + "\n"), std::string::npos) << t.type << " lists itself";
    EXPECT_EQ(t.schema_name(), "apace_msgs/msg/" + std::string(t.type));
  }
  // Features uses Feature: its definition is appended after the header's.
  const std::string f(ros2_schema_text(*find_log_topic("rt/apace/vio/features")));
  EXPECT_NE(f.find("MSG: apace_msgs/Feature\n"), std::string::npos);
}

TEST(McapLog, CdrHasTheEncapsulationHeaderAndRos2Alignment) {
  const LogTopic& t = *find_log_topic("rt/apace/vio/odometry");
  auto s = random_sample(t, 3, 77);
  const auto bytes = cdr_of(t, s.data());
  ASSERT_GE(bytes.size(), 28u);
  EXPECT_EQ(std::vector<std::uint8_t>(bytes.begin(), bytes.begin() + 4), (std::vector<std::uint8_t>{0, 1, 0, 0}));
  // Header_: version u16 at 0, frame u8 at 2, seq u64 aligned to 8, stamp_ns at 16 — offsets
  // counted from the byte after the encapsulation header, as ROS 2 readers count them.
  std::uint64_t seq = 0, stamp = 0;
  std::memcpy(&seq, bytes.data() + 4 + 8, 8);
  std::memcpy(&stamp, bytes.data() + 4 + 16, 8);
  EXPECT_EQ(seq, 77u);
  EXPECT_EQ(stamp, 77'000'000'003ull);
  // Odometry is 24 bytes of header + 58 doubles + 2 bytes (rt/README sizes are the C structs').
  EXPECT_EQ(bytes.size(), 4u + 24u + 58u * 8u + 2u);
}

TEST(McapLog, CdrRejectsBadInput) {
  const LogTopic& t = *find_log_topic("rt/apace/goal");
  auto s = random_sample(t, 1, 1);
  auto bytes = cdr_of(t, s.data());
  std::vector<std::max_align_t> out(64);
  std::vector<std::uint8_t> scratch;
  EXPECT_TRUE(deserialize_cdr(t, bytes.data(), bytes.size(), out.data(), scratch));
  EXPECT_FALSE(deserialize_cdr(t, bytes.data(), 3, out.data(), scratch));
  EXPECT_FALSE(deserialize_cdr(t, bytes.data(), bytes.size() - 8, out.data(), scratch));  // truncated body
  auto bad_bool = bytes;
  bad_bool[4 + 24 + 4 + 1 + 3 + 24] = 7;  // has_yaw after header, goal_id, command, padding, position
  EXPECT_FALSE(deserialize_cdr(t, bad_bool.data(), bad_bool.size(), out.data(), scratch));
  auto xcdr2 = bytes;
  xcdr2[1] = 0x07;
  EXPECT_FALSE(deserialize_cdr(t, xcdr2.data(), xcdr2.size(), out.data(), scratch));
}

// Writes `per_topic` messages of every type; returns their CDR per topic.
std::map<std::string, std::vector<std::vector<std::uint8_t>>> write_all_types(const std::string& path,
                                                                              mcap::Compression c, int per_topic,
                                                                              std::size_t chunk = 256 * 1024,
                                                                              bool close = true) {
  mcap::WriterOptions o;
  o.compression = c;
  o.chunk_size = chunk;
  auto w = mcap::McapWriter::open(path, o);
  EXPECT_TRUE(w);
  std::map<std::string, std::uint16_t> channel;
  for (const auto& t : log_topics()) {
    auto s = w->add_schema(t.schema_name(), "ros2msg", std::string(ros2_schema_text(t)));
    auto ch = w->add_channel(*s, std::string(t.topic), "cdr");
    channel[std::string(t.topic)] = *ch;
  }
  std::map<std::string, std::vector<std::vector<std::uint8_t>>> out;
  std::uint64_t time = 1'700'000'000'000'000'000ull;
  for (int i = 0; i < per_topic; ++i) {
    for (const auto& t : log_topics()) {
      auto s = random_sample(t, static_cast<std::uint32_t>(i * 31 + t.type.size()), static_cast<std::uint64_t>(i + 1));
      auto bytes = cdr_of(t, s.data());
      time += 3'000'000;
      EXPECT_TRUE(w->write({channel[std::string(t.topic)], static_cast<std::uint32_t>(i + 1), time, time - 1000,
                            bytes.data(), bytes.size()}));
      out[std::string(t.topic)].push_back(std::move(bytes));
    }
  }
  if (close) {
    EXPECT_TRUE(w->close());
  } else {
    // A crash: the process ends with the writer open (called in a forked child).
    if (!w->flush()) std::_Exit(1);
    std::_Exit(0);
  }
  return out;
}

// Reads every message back, decodes it through Cyclone and re-serializes: the same bytes.
TEST(McapLog, RoundTripOfEveryMessageType) {
  const auto path = temp_path("all.mcap");
  const auto written = write_all_types(path, mcap::Compression::kZstd, 5);
  auto r = mcap::McapReader::open_file(path);
  ASSERT_TRUE(r);
  std::map<std::uint16_t, std::string> topic_of;
  std::map<std::uint16_t, std::string> schema_of;
  std::map<std::string, std::size_t> next;
  std::vector<std::uint8_t> scratch;
  std::vector<std::max_align_t> sample(700'000 / sizeof(std::max_align_t));
  mcap::ScanCallbacks cb;
  cb.schema = [&](const mcap::Schema& s) { schema_of[s.id] = s.name; };
  cb.channel = [&](const mcap::Channel& c) {
    topic_of[c.id] = c.topic;
    EXPECT_EQ(find_log_topic(c.topic)->schema_name(), schema_of[c.schema_id]);
  };
  cb.message = [&](const mcap::MessageView& m) {
    const std::string& topic = topic_of[m.channel_id];
    const LogTopic& t = *find_log_topic(topic);
    const auto& expected = written.at(topic).at(next[topic]++);
    EXPECT_EQ(std::vector<std::uint8_t>(m.data, m.data + m.size), expected) << topic;
    auto st = deserialize_cdr(t, m.data, m.size, sample.data(), scratch);
    EXPECT_TRUE(st) << topic << ": " << (st ? "" : st.error().message);
    EXPECT_EQ(reinterpret_cast<const rt::msg::Header*>(sample.data())->seq, next[topic]) << topic;
    EXPECT_EQ(cdr_of(t, sample.data()), expected) << topic << ": decode + encode is the identity";
    return true;
  };
  ASSERT_TRUE(r->scan(cb));
  for (const auto& t : log_topics()) EXPECT_EQ(next[std::string(t.topic)], 5u) << t.topic;
  std::filesystem::remove(path);
}

// @mcap/core reads our files (streamed with CRC checks, and indexed), and Foxglove's ros2msg
// parser + CDR reader decode every message with our schema to exactly its length.
class ReferenceReader : public ::testing::TestWithParam<mcap::Compression> {};
TEST_P(ReferenceReader, ReadsAndDecodesOurFiles) {
  ASSERT_TRUE(apace::testing::reference_reader_installed())
      << "the reference reader is not installed: run scripts/install-deps";
  const std::string name(mcap::compression_name(GetParam()));
  const auto path = temp_path("ref_" + name + ".mcap");
  const int per_topic = 6;
  write_all_types(path, GetParam(), per_topic, 512 * 1024);
  const auto r = apace::testing::read_with_reference_reader(path);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  std::map<std::string, std::string> lines;  // topic -> its line; other keys -> value
  std::stringstream ss(r.out);
  for (std::string line; std::getline(ss, line);) {
    const auto sp = line.find(' ');
    if (line.rfind("topic ", 0) == 0) {
      const auto sp2 = line.find(' ', 6);
      lines[line.substr(6, sp2 - 6)] = line.substr(sp2 + 1);
    } else if (sp != std::string::npos) {
      lines[line.substr(0, sp)] = line.substr(sp + 1);
    }
  }
  EXPECT_EQ(lines["profile"], "ros2");
  EXPECT_EQ(lines["footer"], "true");
  EXPECT_EQ(lines["compression"], name);
  EXPECT_EQ(lines["messages"], std::to_string(per_topic * log_topics().size()));
  EXPECT_GE(std::stoi(lines["chunks"]), 3);  // camera frames fill chunks
  for (const auto& t : log_topics()) {
    const std::string& l = lines[std::string(t.topic)];
    const std::string n = std::to_string(per_topic);
    EXPECT_NE(l.find("schema=" + t.schema_name() + " "), std::string::npos) << l;
    EXPECT_NE(l.find("schema_encoding=ros2msg message_encoding=cdr "), std::string::npos) << l;
    EXPECT_NE(l.find("stream=" + n + " indexed=" + n + " decoded=" + n + " size_mismatch=0 "), std::string::npos)
        << t.topic << ": " << l;
    EXPECT_NE(l.find("first_version=" + std::to_string(rt::msg::kVersion) + " "), std::string::npos) << l;
    EXPECT_NE(l.find("seqs=1,2,3,4,5,6"), std::string::npos) << l;
  }
  std::filesystem::remove(path);
}
INSTANTIATE_TEST_SUITE_P(Chunked, ReferenceReader, ::testing::Values(mcap::Compression::kZstd, mcap::Compression::kLz4),
                         [](const auto& p) { return std::string(mcap::compression_name(p.param)); });

TEST(McapLog, InfoAndCsv) {
  const auto path = temp_path("info.mcap");
  const auto written = write_all_types(path, mcap::Compression::kLz4, 4);
  std::stringstream info;
  ASSERT_TRUE(log_info(path, info));
  EXPECT_NE(info.str().find("read from: summary"), std::string::npos) << info.str();
  EXPECT_NE(info.str().find("messages:  32 in "), std::string::npos) << info.str();
  EXPECT_NE(info.str().find("rt/apace/vio/odometry"), std::string::npos);
  std::stringstream csv;
  ASSERT_TRUE(log_export_csv(path, "", csv));
  std::vector<std::string> rows;
  for (std::string l; std::getline(csv, l);) rows.push_back(l);
  ASSERT_EQ(rows.size(), 5u);  // header + 4 odometry messages
  EXPECT_EQ(rows[0].rfind("topic,log_time_ns,publish_time_ns,stamp_ns,seq,x_m,", 0), 0u);
  EXPECT_EQ(rows[1].rfind("rt/apace/vio/odometry,", 0), 0u);
  std::stringstream sp;
  ASSERT_TRUE(log_export_csv(path, "rt/apace/setpoint", sp));
  std::stringstream bad;
  EXPECT_FALSE(log_export_csv(path, "rt/apace/camera/frames", bad));
  std::stringstream cat;
  ASSERT_TRUE(log_cat(path, "rt/apace/goal", 0, cat));
  const std::string goals = cat.str();
  EXPECT_EQ(std::count(goals.begin(), goals.end(), '\n'), 4) << goals;
  EXPECT_NE(goals.find("goal_id="), std::string::npos);
  std::filesystem::remove(path);
}

// A file the writer never closed (a crash): the summary is missing; recover copies the
// complete chunks into a valid file, also when the tail is cut anywhere.
TEST(McapLog, RecoverAnUnclosedAndCutFile) {
  const auto path = temp_path("crash.mcap");
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) write_all_types(path, mcap::Compression::kZstd, 12, 300 * 1024, /*close=*/false);
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  auto r = mcap::McapReader::open_file(path);
  ASSERT_TRUE(r);
  ASSERT_FALSE(r->read_summary());
  const auto full = std::filesystem::file_size(path);
  std::vector<char> bytes(full);
  std::ifstream(path, std::ios::binary).read(bytes.data(), static_cast<std::streamsize>(full));
  std::uint64_t previous = 0;
  for (const double fraction : {1.0, 0.71, 0.43, 0.2}) {
    const auto cut_path = temp_path("cut.mcap");
    std::ofstream(cut_path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(static_cast<double>(full) * fraction));
    const auto out = temp_path("recovered.mcap");
    auto rep = log_recover(cut_path, out, mcap::Compression::kLz4);
    ASSERT_TRUE(rep) << rep.error().message;
    EXPECT_FALSE(rep->input_was_complete);
    EXPECT_FALSE(rep->stopped_at.empty());
    EXPECT_EQ(rep->stopped_at.rfind("offset ", 0), 0u) << rep->stopped_at;
    if (fraction == 1.0) {
      EXPECT_EQ(rep->messages, 12u * 8u);
    } else {
      EXPECT_LT(rep->messages, previous);
    }
    previous = rep->messages;
    auto rr = mcap::McapReader::open_file(out);
    ASSERT_TRUE(rr);
    auto summary = rr->read_summary();
    ASSERT_TRUE(summary) << summary.error().message;
    EXPECT_EQ(summary->statistics->message_count, rep->messages);
    EXPECT_EQ(summary->channels.size(), 8u);
    std::uint64_t n = 0;
    ASSERT_TRUE(rr->scan({nullptr, nullptr, [&](const mcap::MessageView&) { return ++n, true; }}));
    EXPECT_EQ(n, rep->messages);
    std::filesystem::remove(out);
    std::filesystem::remove(cut_path);
  }
  std::filesystem::remove(path);
}

}  // namespace

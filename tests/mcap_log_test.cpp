// The ROS 2 side of the MCAP logs (hil/log_*): generated ros2msg schemas, CDR of every
// message type through Cyclone, round trips through the writer and reader, and the apace-log
// commands (info, cat, export-csv, recover). The reference reader: mcap_conformance_test.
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
#include "mcap_log_samples.hpp"

namespace {
using namespace apace;
using namespace apace::hil;
using namespace apace::testing;

TEST(McapLog, EveryTopicHasAGeneratedRos2Schema) {
  ASSERT_EQ(log_topics().size(), 13u);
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
  const std::string l(ros2_schema_text(*find_log_topic("rt/apace/vio/landmarks")));
  EXPECT_NE(l.find("MSG: apace_msgs/Landmark\n"), std::string::npos);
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
  // Odometry is 24 bytes of header + 58 doubles + 2 bytes, then reset_counter aligned to 4
  // (rt/README sizes are the C structs').
  EXPECT_EQ(bytes.size(), 4u + 24u + 58u * 8u + 2u + 2u + 4u);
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

TEST(McapLog, InfoAndCsv) {
  const auto path = temp_path("info.mcap");
  const auto written = write_all_types(path, mcap::Compression::kLz4, 4);
  std::stringstream info;
  ASSERT_TRUE(log_info(path, info));
  EXPECT_NE(info.str().find("read from: summary"), std::string::npos) << info.str();
  EXPECT_NE(info.str().find("messages:  52 in "), std::string::npos) << info.str();
  EXPECT_NE(info.str().find("rt/apace/vio/odometry"), std::string::npos);
  std::stringstream csv;
  ASSERT_TRUE(log_export_csv(path, "", csv));
  std::vector<std::string> rows;
  for (std::string l; std::getline(csv, l);) rows.push_back(l);
  ASSERT_EQ(rows.size(), 9u);  // header + 4 odometry + 4 ground truth messages (every Odometry topic)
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
      EXPECT_EQ(rep->messages, 13u * 12u);
    } else {
      EXPECT_LT(rep->messages, previous);
    }
    previous = rep->messages;
    auto rr = mcap::McapReader::open_file(out);
    ASSERT_TRUE(rr);
    auto summary = rr->read_summary();
    ASSERT_TRUE(summary) << summary.error().message;
    EXPECT_EQ(summary->statistics->message_count, rep->messages);
    EXPECT_EQ(summary->channels.size(), 13u);
    std::uint64_t n = 0;
    ASSERT_TRUE(rr->scan({nullptr, nullptr, [&](const mcap::MessageView&) { return ++n, true; }}));
    EXPECT_EQ(n, rep->messages);
    std::filesystem::remove(out);
    std::filesystem::remove(cut_path);
  }
  std::filesystem::remove(path);
}

}  // namespace

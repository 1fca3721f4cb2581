#pragma once
// Samples of every log message type for the MCAP log tests: random content (seeded) with a
// valid header, their CDR through Cyclone, and a file holding some of each.
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "apace/hil/log_topics.hpp"
#include "apace/hil/mcap_writer.hpp"
#include "apace/rt/messages.hpp"

namespace apace::testing {
using namespace apace::hil;

inline std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("apace_mcaplog_" + std::to_string(getpid()) + "_" + name)).string();
}
inline std::string read_text(const std::string& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// A sample of topic `t` with every byte random (seeded), then made valid CDR (booleans 0/1)
// and given a recognisable header.
inline std::vector<std::max_align_t> random_sample(const LogTopic& t, std::uint32_t seed, std::uint64_t seq) {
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

inline std::vector<std::uint8_t> cdr_of(const LogTopic& t, const void* sample) {
  CdrWriter w;
  const auto s = w.serialize(t, sample);
  return {s.begin(), s.end()};
}

// Writes `per_topic` messages of every type; returns their CDR per topic.
inline std::map<std::string, std::vector<std::vector<std::uint8_t>>> write_all_types(const std::string& path,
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

}  // namespace apace::testing

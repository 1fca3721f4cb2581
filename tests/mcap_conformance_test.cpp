// The reference reader @mcap/core (with Foxglove's ros2msg parser and CDR reader, run by node:
// tests/mcap_js/read_mcap.mjs) reads and decodes our files, zstd and lz4 chunked.
#include <gtest/gtest.h>

#include "mcap_log_samples.hpp"
#include "mcap_reference_reader.hpp"

namespace {
using namespace apace;
using namespace apace::hil;
using namespace apace::testing;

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

}  // namespace

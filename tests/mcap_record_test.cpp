// apace-record / apace-log / apace-replay as processes: record topics published by the test,
// stop with SIGINT (a complete file, read by our reader and @mcap/core), replay it into a
// subscriber of the test (same payloads in order, fresh stamps), and recover after kill -9.
#include <gtest/gtest.h>

#include <time.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <map>
#include <optional>
#include <thread>

#include "apace/hil/log_topics.hpp"
#include "apace/hil/mcap_reader.hpp"
#include "apace/rt/messages.hpp"
#include "mcap_reference_reader.hpp"
#include "rt_process_harness.hpp"
#include "support/run_tool.hpp"
#include "rt_test_support.hpp"

namespace {
using namespace apace;
using namespace apace::rt;
using apace::rt::testing::ProcessHarness;
using Clock = std::chrono::steady_clock;

std::uint64_t mono_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000000ull + static_cast<std::uint64_t>(ts.tv_nsec);
}

void fill_odometry(msg::Odometry& o, std::uint64_t i) {
  o = msg::Odometry{};
  stamp(o.header, msg::kFrameMapEnu, i, 1000 + i);
  o.position_m[0] = 0.1 * static_cast<double>(i);
  o.position_m[1] = -0.5;
  o.position_m[2] = 1.0 + 0.01 * static_cast<double>(i);
  o.orientation_xyzw[3] = 1.0;
  o.velocity_mps[0] = 3.0;
  o.estimator_state = 1;
}
void fill_frames(msg::CameraFrames& f, std::uint64_t i) {
  stamp(f.header, msg::kFrameCameraLeft, i, 2000 + i);
  f.width_px = msg::kImageWidthPx;
  f.height_px = msg::kImageHeightPx;
  f.exposure_ns = 5'000'000;
  std::memset(f.left, static_cast<int>(i & 0xFF), sizeof f.left);
  std::memset(f.right, static_cast<int>((i * 3) & 0xFF), sizeof f.right);
  f.left[i % sizeof f.left] = 0xAB;
}

// Messages of a file by topic: (header seq, CDR bytes).
std::map<std::string, std::vector<std::pair<std::uint64_t, std::vector<std::uint8_t>>>> read_log(const std::string& path,
                                                                                               bool* ok) {
  std::map<std::string, std::vector<std::pair<std::uint64_t, std::vector<std::uint8_t>>>> out;
  auto r = hil::mcap::McapReader::open_file(path);
  *ok = static_cast<bool>(r);
  if (!r) return out;
  std::map<std::uint16_t, std::string> topics;
  hil::mcap::ScanCallbacks cb;
  cb.channel = [&](const hil::mcap::Channel& c) { topics[c.id] = c.topic; };
  cb.message = [&](const hil::mcap::MessageView& m) {
    std::uint64_t seq = 0;
    if (m.size >= 20) std::memcpy(&seq, m.data + 4 + 8, 8);  // Header_.seq (see mcap_log_test)
    out[topics[m.channel_id]].push_back({seq, {m.data, m.data + m.size}});
    return true;
  };
  *ok = static_cast<bool>(r->scan(cb));
  return out;
}

class McapRecord : public ::testing::Test {
 protected:
  void SetUp() override {
    domain_ = apace::rt::testing::test_domain(17);
    config_ = harness_.write_config(domain_);
    auto p = Participant::create({domain_, apace::rt::testing::udp_config()});
    ASSERT_TRUE(p) << p.error().message;
    participant_ = std::make_unique<Participant>(std::move(*p));
  }
  // Odometry and camera writers, once both see a reader (the recorder's; up to 20 s).
  void start_publishers() {
    auto odo_topic = Topic<msg::Odometry>::create(*participant_);
    auto cam_topic = Topic<msg::CameraFrames>::create(*participant_);
    ASSERT_TRUE(odo_topic && cam_topic);
    auto odo = Writer<msg::Odometry>::create(*participant_, *odo_topic);
    auto cam = Writer<msg::CameraFrames>::create(*participant_, *cam_topic);
    ASSERT_TRUE(odo && cam);
    odo_topic_.emplace(std::move(*odo_topic));
    cam_topic_.emplace(std::move(*cam_topic));
    odo_.emplace(std::move(*odo));
    cam_.emplace(std::move(*cam));
    const auto end = Clock::now() + std::chrono::seconds(20);
    while (Clock::now() < end && (odo_->matched_readers() == 0 || cam_->matched_readers() == 0))
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    ASSERT_TRUE(odo_->matched_readers() > 0 && cam_->matched_readers() > 0) << harness_.all_logs();
  }
  ProcessHarness harness_;
  std::uint32_t domain_ = 0;
  std::string config_;
  std::unique_ptr<Participant> participant_;
  std::optional<Topic<msg::Odometry>> odo_topic_;
  std::optional<Topic<msg::CameraFrames>> cam_topic_;
  std::optional<Writer<msg::Odometry>> odo_;
  std::optional<Writer<msg::CameraFrames>> cam_;
};

TEST_F(McapRecord, RecordStopReadReplay) {
  const std::string file = (harness_.dir() / "flight.mcap").string();
  const pid_t rec = harness_.start("apace-record", {"--config", config_, "--out", file, "--topics",
                                                    "rt/apace/vio/odometry,rt/apace/camera/frames", "--chunk-kib", "2048"});
  ASSERT_GT(rec, 0);
  ASSERT_NO_FATAL_FAILURE(start_publishers());
  const int n = 40;
  for (int i = 1; i <= n; ++i) {  // 30 Hz, as the camera
    ASSERT_TRUE(odo_->publish([&](msg::Odometry& o) { fill_odometry(o, static_cast<std::uint64_t>(i)); }));
    ASSERT_TRUE(cam_->publish([&](msg::CameraFrames& f) { fill_frames(f, static_cast<std::uint64_t>(i)); }));
    std::this_thread::sleep_for(std::chrono::milliseconds(33));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  ASSERT_EQ(harness_.stop(rec, SIGINT, 10.0), 0) << harness_.all_logs();

  // Our reader: the published payloads, in order.
  bool ok = false;
  auto log = read_log(file, &ok);
  ASSERT_TRUE(ok);
  const auto& frames = log["rt/apace/camera/frames"];
  const auto& odoms = log["rt/apace/vio/odometry"];
  EXPECT_GE(frames.size(), static_cast<std::size_t>(n * 9 / 10)) << "reliable frames at 30 Hz on loopback";
  EXPECT_GE(odoms.size(), static_cast<std::size_t>(n * 9 / 10));
  const auto& t = *hil::find_log_topic("rt/apace/camera/frames");
  std::vector<std::max_align_t> sample(t.sample_size() / sizeof(std::max_align_t) + 1);
  std::vector<std::uint8_t> scratch;
  std::uint64_t last = 0;
  for (const auto& [seq, bytes] : frames) {
    EXPECT_GT(seq, last);
    last = seq;
    ASSERT_TRUE(hil::deserialize_cdr(t, bytes.data(), bytes.size(), sample.data(), scratch));
    auto expected = std::make_unique<msg::CameraFrames>();
    fill_frames(*expected, seq);
    const auto* got = reinterpret_cast<const msg::CameraFrames*>(sample.data());
    EXPECT_EQ(std::memcmp(got->left, expected->left, sizeof got->left), 0) << seq;
    EXPECT_EQ(std::memcmp(got->right, expected->right, sizeof got->right), 0) << seq;
    EXPECT_EQ(got->header.stamp_ns, expected->header.stamp_ns);
  }
  const auto info = apace::testing::run_tool("apace-log", "info " + file);
  EXPECT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NE(info.out.find("read from: summary"), std::string::npos) << info.out;
  const auto csv = apace::testing::run_tool("apace-log", "export-csv " + file);
  EXPECT_EQ(csv.exit_code, 0) << csv.err;
  EXPECT_EQ(static_cast<std::size_t>(std::count(csv.out.begin(), csv.out.end(), '\n')), odoms.size() + 1);

  // The reference reader agrees on the counts.
  const auto js = apace::testing::read_with_reference_reader(file);
  ASSERT_EQ(js.exit_code, 0) << js.out;
  EXPECT_NE(js.out.find("topic rt/apace/camera/frames schema=apace_msgs/msg/CameraFrames schema_encoding=ros2msg "
                        "message_encoding=cdr stream=" + std::to_string(frames.size()) + " indexed=" +
                        std::to_string(frames.size()) + " decoded=" + std::to_string(frames.size()) + " size_mismatch=0"),
            std::string::npos)
      << js.out;

  // Replay into a subscriber of the test: same payloads in order, stamps on the replay clock.
  dds_qos_t* q = dds_create_qos();
  {
    QosHandle base = make_qos(MessageTraits<msg::CameraFrames>::kQos);
    dds_copy_qos(q, base.get());
  }
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 64);
  const dds_entity_t reader = dds_create_reader(participant_->get(), cam_topic_->get(), q, nullptr);
  dds_delete_qos(q);
  ASSERT_GT(reader, 0);
  const std::uint64_t replay_start = mono_ns();
  const pid_t rep = harness_.start("apace-replay", {file, "--config", config_, "--topics", "rt/apace/camera/frames",
                                                    "--rate", "1.0", "--wait", "20"});
  ASSERT_GT(rep, 0);
  std::vector<std::pair<std::uint64_t, std::uint64_t>> received;  // (seq, stamp_ns)
  std::size_t next = 0;
  const auto end = Clock::now() + std::chrono::seconds(40);
  auto expected = std::make_unique<msg::CameraFrames>();
  while (Clock::now() < end && received.size() < frames.size()) {
    void* buf[1] = {nullptr};
    dds_sample_info_t si[1];
    const dds_return_t got = dds_take(reader, buf, si, 1, 1);
    if (got <= 0) {
      if (!harness_.running(rep)) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      continue;
    }
    if (si[0].valid_data) {
      const auto* f = static_cast<const msg::CameraFrames*>(buf[0]);
      received.push_back({f->header.seq, f->header.stamp_ns});
      while (next < frames.size() && frames[next].first != f->header.seq) ++next;  // order: only forward
      EXPECT_LT(next, frames.size()) << "frame " << f->header.seq << " out of order or never recorded";
      fill_frames(*expected, f->header.seq);
      EXPECT_EQ(std::memcmp(f->left, expected->left, sizeof f->left), 0);
      EXPECT_EQ(f->width_px, msg::kImageWidthPx);
    }
    dds_return_loan(reader, buf, got);
  }
  const int rc = harness_.stop(rep, SIGTERM, 10.0);
  EXPECT_EQ(rc, 0) << harness_.all_logs();
  EXPECT_GE(received.size(), frames.size() * 9 / 10) << harness_.all_logs();
  for (const auto& [seq, st] : received) {
    EXPECT_GE(st, replay_start) << "re-stamped to the replay clock";
    EXPECT_NE(st, 2000 + seq);
  }
  // The recorded timing is kept: 40 frames at 30 Hz take more than a second to replay.
  if (received.size() >= 2) {
    EXPECT_GT(received.back().second - received.front().second, 800'000'000ull);
  }

  // As fast as possible, in a loop: the frames come round again (a sequence number drops)
  // until the replayer is stopped, which it does cleanly.
  const pid_t loop = harness_.start("apace-replay", {file, "--config", config_, "--topics", "rt/apace/camera/frames",
                                                     "--as-fast-as-possible", "--loop", "--wait", "20"});
  ASSERT_GT(loop, 0);
  std::uint64_t previous = 0, wraps = 0;
  const auto loop_end = Clock::now() + std::chrono::seconds(40);
  while (Clock::now() < loop_end && wraps < 2 && harness_.running(loop)) {
    void* buf[1] = {nullptr};
    dds_sample_info_t si[1];
    const dds_return_t got = dds_take(reader, buf, si, 1, 1);
    if (got <= 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      continue;
    }
    if (si[0].valid_data) {
      const std::uint64_t seq = static_cast<const msg::CameraFrames*>(buf[0])->header.seq;
      if (seq < previous) ++wraps;
      previous = seq;
    }
    dds_return_loan(reader, buf, got);
  }
  EXPECT_GE(wraps, 2u) << harness_.all_logs();
  EXPECT_EQ(harness_.stop(loop, SIGTERM, 10.0), 0) << harness_.all_logs();
}

TEST_F(McapRecord, KillDashNineThenRecover) {
  const std::string file = (harness_.dir() / "crash.mcap").string();
  const pid_t rec = harness_.start("apace-record", {"--config", config_, "--out", file, "--topics",
                                                    "rt/apace/vio/odometry,rt/apace/camera/frames", "--chunk-kib", "1024",
                                                    "--compression", "lz4"});
  ASSERT_GT(rec, 0);
  ASSERT_NO_FATAL_FAILURE(start_publishers());
  for (int i = 1; i <= 30; ++i) {
    ASSERT_TRUE(odo_->publish([&](msg::Odometry& o) { fill_odometry(o, static_cast<std::uint64_t>(i)); }));
    ASSERT_TRUE(cam_->publish([&](msg::CameraFrames& f) { fill_frames(f, static_cast<std::uint64_t>(i)); }));
    std::this_thread::sleep_for(std::chrono::milliseconds(33));
  }
  // Killed while odometry keeps coming: the last chunk is incomplete.
  for (int i = 31; i <= 40; ++i) {
    ASSERT_TRUE(odo_->publish([&](msg::Odometry& o) { fill_odometry(o, static_cast<std::uint64_t>(i)); }));
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_EQ(::kill(rec, SIGKILL), 0);
  harness_.stop(rec, SIGKILL, 5.0);

  const auto info = apace::testing::run_tool("apace-log", "info " + file);
  EXPECT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NE(info.out.find("read from: linear scan"), std::string::npos) << info.out;
  // Reading the cut-off file itself: the complete chunks, then a clean error naming the offset.
  const auto cat = apace::testing::run_tool("apace-log", "cat " + file + " --topic rt/apace/camera/frames");
  EXPECT_EQ(cat.exit_code, 1) << cat.err;
  EXPECT_EQ(cat.err.rfind("apace-log: " + file + ": offset ", 0), 0u) << cat.err;
  EXPECT_NE(cat.out.find("rt/apace/camera/frames #1 "), std::string::npos) << "the complete chunks are printed first";
  const std::string fixed = (harness_.dir() / "recovered.mcap").string();
  const auto rec_out = apace::testing::run_tool("apace-log", "recover " + file + " --out " + fixed);
  ASSERT_EQ(rec_out.exit_code, 0) << rec_out.err;
  EXPECT_NE(rec_out.out.find("recovered "), std::string::npos);
  bool ok = false;
  auto log = read_log(fixed, &ok);
  ASSERT_TRUE(ok);
  auto r = hil::mcap::McapReader::open_file(fixed);
  ASSERT_TRUE(r);
  ASSERT_TRUE(r->read_summary());
  const auto& frames = log["rt/apace/camera/frames"];
  // 30 frames of 614 KB in 1 MiB chunks: every complete chunk's frames are back, in order.
  EXPECT_GE(frames.size(), 15u) << rec_out.out;
  std::uint64_t last = 0;
  for (const auto& [seq, bytes] : frames) {
    EXPECT_GT(seq, last);
    last = seq;
    EXPECT_EQ(bytes.size(), 4u + 24u + 4u + 4u + 8u + 2u * 307200u);
  }
  const auto js = apace::testing::read_with_reference_reader(fixed);
  EXPECT_EQ(js.exit_code, 0) << js.out;
  EXPECT_NE(js.out.find("stream=" + std::to_string(frames.size()) + " indexed=" + std::to_string(frames.size())),
            std::string::npos)
      << js.out;
}

}  // namespace

// apace-vio's front-end work as in flight: rendered pairs published on rt/apace/camera/frames,
// taken by the camera_topic source, the estimator with its back end on its own thread, the
// odometry, features and landmark batches filled. After warm-up project code allocates
// nothing on this thread (the counter sees malloc outside sanitizer builds); OpenCV's calls
// (marked by the estimator) are listed apart. Cyclone receives on its own threads; its write
// path (the publisher's side, not counted here) is measured in rt_alloc_test.
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <memory>
#include <set>
#include <thread>

#include <opencv2/core/utility.hpp>

#include "apace/rt/visual_odometry_source.hpp"
#include "apace/vio/camera_calibration.hpp"
#include "rt_test_support.hpp"
#include "support/alloc_counter.hpp"
#include "support/library_call_counter.hpp"
#include "support/rendered_flight.hpp"

namespace apace::rt {
namespace {

using apace::testing::thread_allocation_count;

struct Counted {
  std::size_t project = 0;
  std::vector<std::size_t> allocating;  // pair indices
};

TEST(VisualOdometrySourceAllocation, CameraTopicPairsAllocateNothingAfterWarmUp) {
  const std::vector<Eigen::Isometry3d> body = apace::testing::wall_flight_body_poses();
  const std::set<std::size_t> blank = {100, 101, 102, 103};
  const std::vector<apace::testing::RenderedPair> pairs = apace::testing::render_wall_flight(body, blank);
  ASSERT_EQ(pairs.size(), body.size());
  auto participant = Participant::create({testing::test_domain(), testing::udp_config()});
  ASSERT_TRUE(participant) << participant.error().message;
  auto topic = Topic<msg::CameraFrames>::create(*participant);
  ASSERT_TRUE(topic);
  auto writer = Writer<msg::CameraFrames>::create(*participant, *topic);
  ASSERT_TRUE(writer);
  auto frames = make_camera_topic_source(*participant, 640, 480);
  ASSERT_TRUE(frames) << frames.error().message;
  auto cal = load_stereo_calibration(std::string(APACE_SOURCE_DIR) + "/config/camera_calibration.yaml");
  ASSERT_TRUE(cal) << cal.error().message;
  StereoVoConfig config = cal->vo_config();
  config.ba_threaded = true;
  auto vo = VisualOdometrySource::create(std::move(*frames), *cal, body.front(), config);
  ASSERT_TRUE(vo) << vo.error().message;
  cv::setNumThreads(1);  // as apace-vio runs it (vio.opencv_threads: 1)
  apace::testing::CountingProbe probe;
  (*vo)->set_library_probe(&probe);
  auto odom = std::make_unique<msg::Odometry>();
  auto features = std::make_unique<msg::Features>();
  auto landmarks = std::make_unique<msg::Landmarks>();

  constexpr std::size_t kWarmUp = 40;
  Counted counted;
  std::size_t processed = 0, landmark_batches = 0;
  const std::uint64_t t0_ns = 1'000'000'000ull;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const std::uint64_t stamp_ns = t0_ns + 50'000'000ull * i;
    ASSERT_TRUE(writer->publish([&](msg::CameraFrames& f) {
      stamp(f.header, msg::kFrameCameraLeft, i + 1, stamp_ns);
      f.width_px = msg::kImageWidthPx, f.height_px = msg::kImageHeightPx;
      std::memcpy(f.left, pairs[i].left.data, sizeof f.left);
      std::memcpy(f.right, pairs[i].right.data, sizeof f.right);
    }));
    if (i == kWarmUp) probe.clear();
    std::size_t mine = 0;
    bool got = false;
    for (int poll = 0; poll < 2000 && !got; ++poll) {  // up to 2 s for the pair to arrive
      const std::size_t before = thread_allocation_count(), inside = probe.inside();
      got = (*vo)->estimate(stamp_ns, *odom);
      if (got) {
        (*vo)->features(i, *features);
        const std::uint16_t n = (*vo)->landmark_batches();
        for (std::uint16_t b = 0; b < n; ++b) (*vo)->landmarks(i, static_cast<std::uint32_t>(i), b, *landmarks);
        landmark_batches += i >= kWarmUp ? n : 0;
      }
      mine += (thread_allocation_count() - before) - (probe.inside() - inside);
      if (!got) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    ASSERT_EQ((*vo)->error(), nullptr) << (*vo)->error()->message;
    if (i < kWarmUp) continue;
    processed += got ? 1 : 0;
    counted.project += mine;
    if (mine > 0) counted.allocating.push_back(i);
  }
  EXPECT_GE(processed, 110u);  // of 120 after warm-up (a pair may be overtaken by the next)
  EXPECT_GT(landmark_batches, 0u);
  EXPECT_EQ(counted.project, 0u) << counted.allocating.size() << " pairs allocated, the first "
                                 << (counted.allocating.empty() ? 0 : counted.allocating[0]);
  apace::testing::print_library_allocations(probe, processed, counted.project);
  EXPECT_GE(probe.calls(static_cast<std::size_t>(LibraryCall::kBuildPyramid)), processed);
}

}  // namespace
}  // namespace apace::rt

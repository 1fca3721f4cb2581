// The VO front end's allocation rule, as in flight (the back end on its own thread): after
// warm-up, project code on the front-end thread allocates nothing, on measured frames, at
// keyframes (the back end's job posted, its result applied, the landmarks published), through
// a loss and at a relocalization. OpenCV's own allocations are counted per call and listed
// (LibraryCallProbe marks the calls). The counter sees malloc outside sanitizer builds, so
// Ceres's and OpenCV's allocations count; in sanitizer builds only operator new is seen.
#include <gtest/gtest.h>

#include <set>
#include <vector>

#include <opencv2/core/utility.hpp>

#include "apace/vio/stereo_vo.hpp"
#include "support/alloc_counter.hpp"
#include "support/library_call_counter.hpp"
#include "support/rendered_flight.hpp"

namespace apace {
namespace {

using testing::CountingProbe;
using testing::print_library_allocations;
using testing::thread_allocation_count;

StereoVoConfig config(bool imu) {
  const PinholeCamera cam = PinholeCamera::from_spec(CameraSpec{});
  StereoVoConfig c;
  c.width_px = cam.width_px, c.height_px = cam.height_px;
  c.fx = cam.fx, c.fy = cam.fy, c.cx = cam.cx, c.cy = cam.cy;
  c.baseline_m = StereoRig{}.baseline_m;
  c.ba_threaded = true;
  c.imu = imu;
  return c;
}

TEST(VioAllocation, ProjectCodeOnTheFrontEndThreadAllocatesNothingAfterWarmUp) {
  const std::vector<Eigen::Isometry3d> body = testing::wall_flight_body_poses();
  const std::set<std::size_t> blank = {100, 101, 102, 103, 120, 121, 122, 123, 124, 125, 126, 127, 128, 129, 130, 131};
  const std::vector<testing::RenderedPair> pairs = testing::render_wall_flight(body, blank);
  ASSERT_EQ(pairs.size(), body.size());
  cv::setNumThreads(1);  // as apace-vio runs it (vio.opencv_threads: 1): the pool's tasks allocate too
  auto vo = StereoVo::create(config(false));
  ASSERT_TRUE(vo) << vo.error().message;
  CountingProbe probe;
  vo->set_library_probe(&probe);
  ASSERT_TRUE(vo->reset(body.front() * StereoRig{}.T_body_left()));
  constexpr std::size_t kWarmUp = 40;  // 2 s: the back end's window filled, every scratch buffer grown
  VoFrame frame;
  std::size_t project = 0, keyframes = 0, applied = 0, lost = 0, relocalized = 0, measured = 0;
  std::vector<std::size_t> allocating;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    if (i == kWarmUp) probe.clear();
    const std::size_t before = thread_allocation_count(), inside_before = probe.inside();
    ASSERT_TRUE(vo->process(pairs[i].left, pairs[i].right, 0.05 * static_cast<double>(i), &frame));
    const std::size_t mine = (thread_allocation_count() - before) - (probe.inside() - inside_before);
    if (i < kWarmUp) continue;
    project += mine;
    if (mine > 0) allocating.push_back(i);
    keyframes += frame.ba_posted ? 1 : 0;
    applied += frame.ba_applied ? 1 : 0;
    lost += frame.lost ? 1 : 0;
    relocalized += frame.relocalized ? 1 : 0;
    measured += !frame.lost && !frame.initializing ? 1 : 0;
  }
  // What the flight went through after warm-up (else the rule would be checked on less).
  EXPECT_GE(keyframes, 5u);  // threaded: a keyframe finding the back end busy is dropped
  EXPECT_GE(applied, 5u);
  EXPECT_GE(lost, 12u);
  EXPECT_GE(relocalized, 1u);
  EXPECT_GE(measured, 80u);
  EXPECT_EQ(project, 0u) << allocating.size() << " frames allocated, the first " << (allocating.empty() ? 0 : allocating[0]);
  const std::size_t frames = pairs.size() - kWarmUp;
  print_library_allocations(probe, frames, project);
  // The probe saw the calls: one pyramid per frame, KLT on every frame with tracks.
  EXPECT_EQ(probe.calls(static_cast<std::size_t>(LibraryCall::kBuildPyramid)), frames);
  EXPECT_GE(probe.calls(static_cast<std::size_t>(LibraryCall::kOpticalFlow)), 2 * measured);
  EXPECT_GE(probe.calls(static_cast<std::size_t>(LibraryCall::kPnpRansac)), measured);
}

}  // namespace
}  // namespace apace

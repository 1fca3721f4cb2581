// The VO front end's allocation rule, as in flight (the back end on its own thread): after
// warm-up, project code on the front-end thread allocates nothing, on measured frames, at
// keyframes (the back end's job posted, its result applied, the landmarks published), through
// a loss and at a relocalization. OpenCV's own allocations are counted per call and listed
// (LibraryCallProbe marks the calls). The counter sees malloc outside sanitizer builds, so
// Ceres's and OpenCV's allocations count; in sanitizer builds only operator new is seen.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <set>
#include <vector>

#include <opencv2/core/utility.hpp>

#include "apace/hil/renderer.hpp"
#include "apace/vio/library_call_probe.hpp"
#include "apace/vio/stereo_vo.hpp"
#include "support/alloc_counter.hpp"
#include "support/render_scenes.hpp"

namespace apace {
namespace {

using testing::thread_allocation_count;

// Allocations inside the marked OpenCV calls, per call.
class CountingProbe final : public LibraryCallProbe {
 public:
  void enter(LibraryCall c) noexcept override {
    if (depth_++ == 0) current_ = c, start_ = thread_allocation_count();
  }
  void leave(LibraryCall) noexcept override {
    if (--depth_ != 0) return;
    const std::size_t n = thread_allocation_count() - start_;
    allocations_[static_cast<std::size_t>(current_)] += n;
    ++calls_[static_cast<std::size_t>(current_)];
    inside_ += n;
  }
  std::size_t inside() const noexcept { return inside_; }
  std::size_t allocations(std::size_t c) const noexcept { return allocations_[c]; }
  std::size_t calls(std::size_t c) const noexcept { return calls_[c]; }
  void clear() noexcept { allocations_ = {}, calls_ = {}, inside_ = 0; }

 private:
  int depth_ = 0;
  LibraryCall current_ = LibraryCall::kBuildPyramid;
  std::size_t start_ = 0, inside_ = 0;
  std::array<std::size_t, kLibraryCallCount> allocations_{}, calls_{};
};

struct Pair {
  cv::Mat left, right;
};

// 8 s past a rich wall, there and back (20 Hz): turns and keyframes all along.
std::vector<Eigen::Isometry3d> flight() {
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < 160; ++i) {
    const double t = 0.05 * i;
    const double x = -3.0 + 3.0 * std::sin(0.4 * t);
    poses.push_back(testing::body_pose({x, 0.3, 1.4 + 0.1 * std::sin(2.0 * t)}, 0.785 + 0.15 * std::sin(0.9 * t)));
  }
  return poses;
}

std::vector<Pair> render(const std::vector<Eigen::Isometry3d>& body, const std::set<std::size_t>& blank) {
  Scenario s = testing::bare_room({-10, -5, 0}, {10, 5, 4});
  s.obstacles.push_back(testing::box({0.0, 3.0, 1.5}, {16.0, 0.4, 3.0}, Texture::kRich));
  const PinholeCamera cam = PinholeCamera::from_spec(s.camera);
  const StereoRig rig;
  auto renderer = Renderer::create(s, cam, RenderConfig{});
  EXPECT_TRUE(renderer.has_value());
  std::vector<Pair> pairs;
  if (!renderer) return pairs;
  Rng noise(11);
  for (std::size_t i = 0; i < body.size(); ++i) {
    Pair p;
    EXPECT_TRUE(renderer->render(body[i] * rig.T_body_left(), &noise, &p.left, nullptr).has_value());
    EXPECT_TRUE(renderer->render(body[i] * rig.T_body_right(), &noise, &p.right, nullptr).has_value());
    if (blank.count(i)) p.left.setTo(cv::Scalar(128)), p.right.setTo(cv::Scalar(128));
    pairs.push_back(p);
  }
  return pairs;
}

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
  const std::vector<Eigen::Isometry3d> body = flight();
  const std::set<std::size_t> blank = {100, 101, 102, 103, 120, 121, 122, 123, 124, 125, 126, 127, 128, 129, 130, 131};
  const std::vector<Pair> pairs = render(body, blank);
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
  std::printf("OpenCV's allocations on the front-end thread, %zu frames after warm-up (%s):\n", frames,
              testing::thread_allocation_sees_malloc() ? "malloc seen" : "operator new only");
  std::size_t opencv = 0;
  for (std::size_t c = 0; c < kLibraryCallCount; ++c) {
    opencv += probe.allocations(c);
    std::printf("  %-30s %6zu calls %7zu allocations (%.1f per frame)\n", library_call_name(static_cast<LibraryCall>(c)),
                probe.calls(c), probe.allocations(c), static_cast<double>(probe.allocations(c)) / static_cast<double>(frames));
  }
  std::printf("  total %zu (%.1f per frame); project code %zu\n", opencv, static_cast<double>(opencv) / static_cast<double>(frames),
              project);
  // The probe saw the calls: one pyramid per frame, KLT on every frame with tracks.
  EXPECT_EQ(probe.calls(static_cast<std::size_t>(LibraryCall::kBuildPyramid)), frames);
  EXPECT_GE(probe.calls(static_cast<std::size_t>(LibraryCall::kOpticalFlow)), 2 * measured);
  EXPECT_GE(probe.calls(static_cast<std::size_t>(LibraryCall::kPnpRansac)), measured);
}

}  // namespace
}  // namespace apace

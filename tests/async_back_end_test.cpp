// The VO's back end on its own thread: a posted keyframe comes back as the same bits the
// inline solve gives, a cleared window starts over, and destruction with a job pending joins.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include <random>

#include "apace/vio/async_back_end.hpp"

namespace apace {
namespace {

const StereoIntrinsics kCam{343.2, 442.1, 319.5, 239.5, 0.05};

Eigen::Isometry3d camera_pose(int k) {
  Eigen::Matrix3d R;
  R << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = Eigen::Vector3d(0.1 * k, 0.2 * k, 1.5);
  return T;
}

// Keyframe k's job: 80 points 4 m ahead, seen exactly from camera_pose(k), whose stated pose
// is off by a few centimetres after the first.
BackEndJob job(int k) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> y(-2.0, 3.0), z(0.3, 2.7);
  BackEndJob j;
  j.keyframe_id = k;
  j.T_world_cam = camera_pose(k);
  if (k > 0) j.T_world_cam.translation() += Eigen::Vector3d(0.02, -0.03, 0.01);
  const Eigen::Isometry3d T_cw = camera_pose(k).inverse();
  for (std::int64_t id = 0; id < 80; ++id) {
    const Eigen::Vector3d p(4.0, y(rng), z(rng));
    const Eigen::Vector3d pc = T_cw * p;
    BaObservation o;
    o.landmark_id = id;
    o.uv_left = {kCam.fx * pc.x() / pc.z() + kCam.cx, kCam.fy * pc.y() / pc.z() + kCam.cy};
    o.u_right = kCam.fx * (pc.x() - kCam.baseline_m) / pc.z() + kCam.cx;
    j.observations.push_back(o);
    j.initial_landmarks.emplace_back(id, p);
  }
  return j;
}

SlidingWindowBa window() {
  auto ba = SlidingWindowBa::create(BaConfig{}, kCam);
  EXPECT_TRUE(ba.has_value());
  return std::move(*ba);
}

BackEndResult posted(AsyncBackEnd& back, BackEndJob j) {
  EXPECT_TRUE(back.post(j));
  back.wait_idle();
  std::optional<BackEndResult> r = back.take();
  EXPECT_TRUE(r.has_value());
  return r ? *r : BackEndResult{};
}

TEST(AsyncBackEnd, GivesTheInlineSolvesBits) {
  SlidingWindowBa inline_window = window();
  AsyncBackEnd back(window(), /*own_thread=*/true);
  for (int k = 0; k < 4; ++k) {
    const BackEndResult a = run_back_end_job(inline_window, job(k));
    const BackEndResult b = posted(back, job(k));
    EXPECT_EQ(a.usable, b.usable) << k;
    EXPECT_EQ(a.summary.keyframes, b.summary.keyframes);
    EXPECT_EQ(a.T_after.matrix(), b.T_after.matrix()) << k;
    ASSERT_EQ(a.landmarks.size(), b.landmarks.size());
    for (std::size_t i = 0; i < a.landmarks.size(); ++i) EXPECT_EQ(a.landmarks[i].second, b.landmarks[i].second);
  }
  EXPECT_FALSE(back.take().has_value());  // taken once
  EXPECT_EQ(back.dropped(), 0u);
}

TEST(AsyncBackEnd, ClearStartsTheWindowOver) {
  AsyncBackEnd back(window(), /*own_thread=*/true);
  posted(back, job(0));
  EXPECT_EQ(posted(back, job(1)).summary.keyframes, 2);
  back.clear();
  EXPECT_EQ(posted(back, job(2)).summary.keyframes, 1);
}

// On the host's thread (a node runner's): nothing is solved until the host serves it, then
// the same bits as its own thread gives; the host stops and joins it before it goes.
TEST(AsyncBackEnd, OnTheHostsThreadSolvesOnlyWhileServed) {
  SlidingWindowBa inline_window = window();
  AsyncBackEnd back(window(), /*own_thread=*/false);
  BackEndJob first = job(0);
  ASSERT_TRUE(back.post(first));
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_FALSE(back.take().has_value()) << "solved without a thread serving it";
  {
    WorkerThread host(back);
    back.wait_idle();
    const std::optional<BackEndResult> r = back.take();
    ASSERT_TRUE(r.has_value());
    EXPECT_EQ(r->T_after.matrix(), run_back_end_job(inline_window, job(0)).T_after.matrix());
  }
  BackEndJob second = job(1);
  EXPECT_TRUE(back.post(second));  // accepted, never solved: the host stopped serving
}

TEST(AsyncBackEnd, DestructionWithAJobPendingJoins) {
  for (int i = 0; i < 5; ++i) {
    AsyncBackEnd back(window(), /*own_thread=*/true);
    BackEndJob first = job(0), second = job(1);
    back.post(first);
    back.post(second);  // usually dropped: the first is still pending or running
  }
  SUCCEED();  // reaching here means every destructor joined its thread
}

}  // namespace
}  // namespace apace

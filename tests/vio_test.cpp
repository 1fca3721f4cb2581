// modules/vio on rendered images: a straight flight past a rich wall keeps a small error, a
// bare wall is reported lost, a jump in the pictures is rejected and a blind stretch follows
// the motion prior, the back end runs on keyframes, the same input gives the same output, bad
// input is an error.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <set>

#include <Eigen/Eigenvalues>

#include "apace/hil/renderer.hpp"
#include "apace/vio/stereo_vo.hpp"
#include "support/render_scenes.hpp"

namespace apace {
namespace {

using testing::body_pose;
using testing::box;

StereoVoConfig vo_config(const PinholeCamera& cam, const StereoRig& rig) {
  StereoVoConfig c;
  c.width_px = cam.width_px, c.height_px = cam.height_px;
  c.fx = cam.fx, c.fy = cam.fy, c.cx = cam.cx, c.cy = cam.cy;
  c.baseline_m = rig.baseline_m;
  return c;
}

struct Flight {
  std::vector<VoFrame> frames;
  std::vector<Eigen::Vector3d> truth;  // left camera positions
  double rmse_m = 0;
  int lost = 0;
};

// What a flight feeds the VO besides the truth: frames whose images come from another body
// pose (a jump in the pictures), frames with blank images, and the VO's configuration.
struct FlightInput {
  std::map<std::size_t, Eigen::Isometry3d> image_pose;
  std::set<std::size_t> blank;
  std::map<std::size_t, cv::Rect> masked;  // grey in both images (an occluder)
  std::function<void(StereoVoConfig*)> configure;
};

// Renders the stereo pair at each body pose (noise seeded) and runs the VO from the true start.
Flight fly(const Scenario& scene, const std::vector<Eigen::Isometry3d>& body, std::uint64_t seed,
           const FlightInput& in = {}) {
  const PinholeCamera cam = PinholeCamera::from_spec(scene.camera);
  const StereoRig rig;
  auto renderer = Renderer::create(scene, cam, RenderConfig{});
  EXPECT_TRUE(renderer.has_value());
  StereoVoConfig config = vo_config(cam, rig);
  if (in.configure) in.configure(&config);
  auto vo = StereoVo::create(config);
  EXPECT_TRUE(vo.has_value());
  Flight f;
  if (!renderer || !vo) return f;
  EXPECT_TRUE(vo->reset(body.front() * rig.T_body_left()).has_value());
  Rng noise(seed);
  double sq = 0;
  for (std::size_t i = 0; i < body.size(); ++i) {
    cv::Mat l, r;
    const auto moved = in.image_pose.find(i);
    const Eigen::Isometry3d seen = moved == in.image_pose.end() ? body[i] : moved->second;
    EXPECT_TRUE(renderer->render(seen * rig.T_body_left(), &noise, &l, nullptr).has_value());
    EXPECT_TRUE(renderer->render(seen * rig.T_body_right(), &noise, &r, nullptr).has_value());
    if (in.blank.count(i)) l.setTo(cv::Scalar(128)), r.setTo(cv::Scalar(128));
    if (const auto m = in.masked.find(i); m != in.masked.end()) l(m->second).setTo(cv::Scalar(128)), r(m->second).setTo(cv::Scalar(128));
    auto fr = vo->process(l, r, 0.05 * static_cast<double>(i));
    EXPECT_TRUE(fr.has_value());
    if (!fr) return f;
    const Eigen::Vector3d t = (body[i] * rig.T_body_left()).translation();
    sq += (fr->T_world_cam.translation() - t).squaredNorm();
    f.lost += fr->lost ? 1 : 0;
    f.frames.push_back(*fr);
    f.truth.push_back(t);
  }
  f.rmse_m = std::sqrt(sq / static_cast<double>(body.size()));
  return f;
}

// A 16 m rich wall along +y; the camera flies 6 m along x at 2 m/s (20 Hz), 2.5 m from it,
// looking 45 deg towards it, with a gentle bob in height and yaw.
Scenario wall_scene(Texture t) {
  Scenario s = testing::bare_room({-10, -5, 0}, {10, 5, 4});
  s.obstacles.push_back(box({0.0, 3.0, 1.5}, {16.0, 0.4, 3.0}, t));
  return s;
}
std::vector<Eigen::Isometry3d> straight_flight() {
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < 60; ++i) {
    const double t = 0.05 * i;
    poses.push_back(body_pose({-4.0 + 2.0 * t, 0.3, 1.4 + 0.1 * std::sin(2.0 * t)}, 0.785 + 0.1 * std::sin(1.5 * t)));
  }
  return poses;
}

// Stated bound: RMSE below 5 cm over the 6 m flight, no lost frame, dozens of inliers.
TEST(StereoVo, StraightFlightPastRichWallKeepsRmseBelow5cm) {
  const Flight f = fly(wall_scene(Texture::kRich), straight_flight(), 3);
  ASSERT_EQ(f.frames.size(), 60u);
  EXPECT_EQ(f.lost, 0);
  EXPECT_LT(f.rmse_m, 0.05);
  EXPECT_LT((f.frames.back().T_world_cam.translation() - f.truth.back()).norm(), 0.10);
  int min_matched = 1 << 30;
  for (std::size_t i = 1; i < f.frames.size(); ++i) min_matched = std::min(min_matched, f.frames[i].matched);
  EXPECT_GE(min_matched, 30);
}

// Facing a bare wall from the start: nothing passes the absolute corner threshold, so the VO
// never gets a map: every frame is initializing (not lost), no point is kept, and the pose is
// the reset pose (the stated initialization policy).
TEST(StereoVo, TexturelessWallNeverInitializes) {
  const Scenario s = testing::bare_room({-10, -5, 0}, {10, 5, 4});
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < 20; ++i) poses.push_back(body_pose({6.0 + 0.1 * i, 0.0, 1.5}, 0.0));
  const Flight f = fly(s, poses, 5);
  ASSERT_EQ(f.frames.size(), 20u);
  EXPECT_EQ(f.lost, 0);
  for (const VoFrame& fr : f.frames) {
    EXPECT_TRUE(fr.initializing);
    EXPECT_EQ(fr.matched, 0);
    EXPECT_EQ(fr.triangulated, 0);
    EXPECT_TRUE(fr.tracks.empty());
  }
  EXPECT_NEAR((f.frames.back().T_world_cam.translation() - f.truth.back()).norm(), 1.9, 1e-6);
}

double error_at(const Flight& f, std::size_t i) { return (f.frames[i].T_world_cam.translation() - f.truth[i]).norm(); }

// One frame's pictures taken 0.5 m to the side of the true pose (what a wrong-by-one-period
// match on a repetitive texture does to PnP): the prior rejects the jump and counts it, the
// estimate stays on the motion; without the prior the estimate takes the jump.
TEST(StereoVo, AJumpInThePicturesIsRejectedAndCounted) {
  std::vector<Eigen::Isometry3d> body = straight_flight();
  FlightInput in;
  Eigen::Isometry3d moved = body[30];
  moved.translation() += Eigen::Vector3d(0.0, -0.5, 0.0);
  in.image_pose[30] = moved;
  const Flight f = fly(wall_scene(Texture::kRich), body, 3, in);
  ASSERT_EQ(f.frames.size(), 60u);
  int rejected = 0;
  for (const VoFrame& fr : f.frames) rejected += fr.rejected_jump ? 1 : 0;
  EXPECT_GE(rejected, 1);
  EXPECT_TRUE(f.frames[30].rejected_jump);
  EXPECT_TRUE(f.frames[30].lost);
  EXPECT_LT(error_at(f, 30), 0.1);
  EXPECT_LT(error_at(f, 59), 0.15);
  in.configure = [](StereoVoConfig* c) { c->motion_prior = false, c->bundle_adjustment = false; };
  const Flight old = fly(wall_scene(Texture::kRich), body, 3, in);
  ASSERT_EQ(old.frames.size(), 60u);
  EXPECT_FALSE(old.frames[30].rejected_jump);
  EXPECT_GT(error_at(old, 30), 0.3);
}

// Ten blank frames mid-flight (0.5 s at 2 m/s): lost, the estimate follows the constant-
// velocity prediction instead of freezing, and tracking resumes without a jump.
TEST(StereoVo, ABlindStretchFollowsThePrediction) {
  std::vector<Eigen::Isometry3d> body = straight_flight();
  FlightInput in;
  for (std::size_t i = 20; i < 30; ++i) in.blank.insert(i);
  const Flight f = fly(wall_scene(Texture::kRich), body, 4, in);
  ASSERT_EQ(f.frames.size(), 60u);
  for (std::size_t i = 20; i < 30; ++i) EXPECT_TRUE(f.frames[i].lost) << i;
  EXPECT_FALSE(f.frames[31].lost);
  EXPECT_LT(error_at(f, 29), 0.15);  // a frozen pose would be 0.9 m behind
  double max_step = 0;
  for (std::size_t i = 30; i < 40; ++i) {
    max_step = std::max(max_step, (f.frames[i].T_world_cam.translation() - f.frames[i - 1].T_world_cam.translation()).norm());
  }
  EXPECT_LT(max_step, 0.2);  // 0.1 m per frame flown
}

// Four blank frames mid-flight (0.2 s): lost, then the map from before the loss is found again
// in the next textured frame and tracking resumes on it; without relocalization it resumes on
// a map rebuilt at the prediction.
TEST(StereoVo, AShortLossRelocalizesAgainstTheMapFromBefore) {
  FlightInput in;
  for (std::size_t i = 20; i < 24; ++i) in.blank.insert(i);
  const Flight f = fly(wall_scene(Texture::kRich), straight_flight(), 6, in);
  ASSERT_EQ(f.frames.size(), 60u);
  for (std::size_t i = 20; i < 24; ++i) EXPECT_TRUE(f.frames[i].lost) << i;
  int relocalized = 0;
  for (const VoFrame& fr : f.frames) relocalized += fr.relocalized ? 1 : 0;
  EXPECT_EQ(relocalized, 1);
  EXPECT_TRUE(f.frames[24].relocalized);
  EXPECT_FALSE(f.frames[24].lost);
  EXPECT_EQ(f.frames[0].reset_counter, 1u);   // the first map
  EXPECT_EQ(f.frames[23].reset_counter, 1u);  // a loss alone is no reset: the prediction is continuous
  EXPECT_EQ(f.frames[24].reset_counter, 2u);  // the relocalization's correction is
  EXPECT_EQ(f.frames.back().reset_counter, 2u);
  EXPECT_LT(error_at(f, 24), 0.05);
  EXPECT_LT(f.rmse_m, 0.05);
  in.configure = [](StereoVoConfig* c) { c->relocalize_s = 0.0; };
  const Flight off = fly(wall_scene(Texture::kRich), straight_flight(), 6, in);
  ASSERT_EQ(off.frames.size(), 60u);
  for (const VoFrame& fr : off.frames) EXPECT_FALSE(fr.relocalized);
  EXPECT_EQ(off.frames.back().reset_counter, 1u);
  EXPECT_TRUE(off.frames[24].lost);  // the rebuilt map is empty (blank pictures): one more lost frame
}

// The left half of the view occluded for 0.2 s, then 0.2 s blind, then the right half
// occluded for 0.4 s: the last measured frame held only right-half points, none in view when
// the pictures return, but the window's keyframes from before the occlusion observed the
// left half. Relocalization finds the map from before the loss through them at the first
// textured frame; against the last measured frame alone (relocalize_window off) it never
// does: the snapshot expires before those points come back into view.
TEST(StereoVo, ALossRelocalizesAgainstTheWindowsLandmarks) {
  FlightInput in;
  const cv::Rect left_half(0, 0, 320, 480), right_half(320, 0, 320, 480);
  for (std::size_t i = 20; i < 24; ++i) in.masked[i] = left_half;
  for (std::size_t i = 24; i < 28; ++i) in.blank.insert(i);
  for (std::size_t i = 28; i < 36; ++i) in.masked[i] = right_half;
  std::vector<Eigen::Isometry3d> slow;  // 0.5 m/s: KLT re-finds a view 9 frames old (0.2 m away)
  for (int i = 0; i < 60; ++i) slow.push_back(body_pose({-4.0 + 0.025 * i, 0.3, 1.4}, 0.785));
  const Flight f = fly(wall_scene(Texture::kRich), slow, 6, in);
  ASSERT_EQ(f.frames.size(), 60u);
  for (std::size_t i = 20; i < 24; ++i) EXPECT_FALSE(f.frames[i].lost) << i;
  for (std::size_t i = 24; i < 28; ++i) EXPECT_TRUE(f.frames[i].lost) << i;
  EXPECT_TRUE(f.frames[28].relocalized);
  EXPECT_FALSE(f.frames[28].lost);
  EXPECT_GE(f.frames[28].matched, 15);
  EXPECT_EQ(f.frames[28].reset_counter, 2u);
  EXPECT_LT(error_at(f, 28), 0.05);
  EXPECT_LT(f.rmse_m, 0.05);
  in.configure = [](StereoVoConfig* c) { c->relocalize_window = false; };
  const Flight alone = fly(wall_scene(Texture::kRich), slow, 6, in);
  ASSERT_EQ(alone.frames.size(), 60u);
  for (std::size_t i = 20; i < 24; ++i) EXPECT_FALSE(alone.frames[i].lost) << i;
  for (const VoFrame& fr : alone.frames) EXPECT_FALSE(fr.relocalized);
  EXPECT_TRUE(alone.frames[28].lost);  // the map is rebuilt there at the prediction
  EXPECT_EQ(alone.frames.back().reset_counter, 1u);
}

// The back end solves on keyframes, its result is applied and the flight stays accurate.
TEST(StereoVo, TheBackEndSolvesWindowsOfKeyframes) {
  const Flight f = fly(wall_scene(Texture::kRich), straight_flight(), 5);
  ASSERT_EQ(f.frames.size(), 60u);
  int solved = 0, applied = 0, max_window = 0;
  for (const VoFrame& fr : f.frames) {
    solved += fr.ba.residual_blocks > 0 ? 1 : 0;
    applied += fr.ba_applied ? 1 : 0;
    max_window = std::max(max_window, fr.ba.keyframes);
  }
  EXPECT_GE(solved, 10);  // every 4th frame at least
  EXPECT_GE(applied, 10);
  EXPECT_EQ(max_window, StereoVoConfig{}.ba.window_keyframes);
  EXPECT_LT(f.rmse_m, 0.05);
}

// Flight mode: the back end on its thread; the front end picks results up when ready. Which
// frames see them depends on the machine, so only the outcome is asserted.
TEST(StereoVo, TheThreadedBackEndIsAppliedAndKeepsTheFlightAccurate) {
  FlightInput in;
  in.configure = [](StereoVoConfig* c) { c->ba_threaded = true; };
  const Flight f = fly(wall_scene(Texture::kRich), straight_flight(), 5, in);
  ASSERT_EQ(f.frames.size(), 60u);
  int posted = 0, applied = 0;
  for (const VoFrame& fr : f.frames) posted += fr.ba_posted ? 1 : 0, applied += fr.ba_applied ? 1 : 0;
  EXPECT_GE(posted, 5);
  EXPECT_GE(applied, 3);
  EXPECT_LT(f.rmse_m, 0.05);
}

double position_sigma(const VoFrame& f) { return std::sqrt(f.pose_covariance.topLeftCorner<3, 3>().trace()); }

// The published covariance: positive definite on every frame, an honest bound of the error
// while tracking (3 sigma covers it on most frames; not many times larger either), growing
// across a blind stretch, and unknown while initializing.
TEST(StereoVo, TheCovarianceBoundsTheErrorAndGrowsWhileLost) {
  FlightInput in;
  for (std::size_t i = 20; i < 30; ++i) in.blank.insert(i);
  const Flight f = fly(wall_scene(Texture::kRich), straight_flight(), 4, in);
  ASSERT_EQ(f.frames.size(), 60u);
  int covered = 0, measured = 0;
  double ratio_sum = 0;
  for (std::size_t i = 0; i < f.frames.size(); ++i) {
    const VoFrame& fr = f.frames[i];
    const Eigen::SelfAdjointEigenSolver<PoseCovariance> eig(fr.pose_covariance);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0) << i;
    if (fr.lost || !fr.has_measurement_covariance) continue;
    ++measured;
    covered += error_at(f, i) <= 3.0 * position_sigma(fr) ? 1 : 0;
    ratio_sum += error_at(f, i) / position_sigma(fr);
  }
  ASSERT_GE(measured, 40);
  EXPECT_GE(covered, measured * 8 / 10);
  EXPECT_GT(ratio_sum / measured, 0.05);  // not a covariance that covers everything by being huge
  for (std::size_t i = 21; i < 30; ++i) EXPECT_GT(position_sigma(f.frames[i]), position_sigma(f.frames[i - 1])) << i;
  EXPECT_GT(position_sigma(f.frames[29]), error_at(f, 29));
  FlightInput bare;
  const Scenario room = testing::bare_room({-10, -5, 0}, {10, 5, 4});
  const Flight init = fly(room, {body_pose({6.0, 0.0, 1.5}, 0.0)}, 5, bare);
  ASSERT_EQ(init.frames.size(), 1u);
  EXPECT_TRUE(init.frames[0].initializing);
  EXPECT_EQ(init.frames[0].pose_covariance(0, 0), StereoVo::kUnknownVariance);
}

// Keyframes publish the landmarks: unique ids, on the wall's face where the map is right, with
// their observation counts growing along their tracks; besides the live tracks, the window's
// landmarks whose tracks ended (the camera flies past them), live ones first.
TEST(StereoVo, KeyframesPublishLandmarksOnTheWall) {
  const Flight f = fly(wall_scene(Texture::kRich), straight_flight(), 5);
  ASSERT_EQ(f.frames.size(), 60u);
  int sets = 0, max_obs = 0, held = 0;
  for (const VoFrame& fr : f.frames) {
    if (!fr.landmarks_updated) {
      EXPECT_TRUE(fr.landmarks.empty());
      continue;
    }
    ++sets;
    std::set<std::int64_t> ids, tracked;
    for (const VoTrack& t : fr.tracks) tracked.insert(t.id);
    int on_face = 0;
    bool past_live = false;
    for (const VoLandmark& l : fr.landmarks) {
      ids.insert(l.id);
      const bool live = tracked.count(l.id) > 0;
      EXPECT_FALSE(live && past_live) << "a live landmark after a held one";
      past_live = past_live || !live;
      held += live ? 0 : 1;
      on_face += std::abs(l.position_world.y() - 2.8) < 0.1 ? 1 : 0;  // the wall's face towards the camera
      EXPECT_GT(l.depth_sigma_m, 0.0);
      EXPECT_GE(l.observations, 1);
      EXPECT_LT(l.reprojection_px, 2.0);
      max_obs = std::max(max_obs, l.observations);
    }
    EXPECT_EQ(ids.size(), fr.landmarks.size());
    EXPECT_GE(on_face, static_cast<int>(fr.landmarks.size()) * 9 / 10);
  }
  EXPECT_GE(sets, 10);
  EXPECT_GE(max_obs, 10);
  EXPECT_GT(held, 0);
}

TEST(StereoVo, SameInputSameOutput) {
  const Flight a = fly(wall_scene(Texture::kRich), straight_flight(), 9);
  const Flight b = fly(wall_scene(Texture::kRich), straight_flight(), 9);
  ASSERT_EQ(a.frames.size(), b.frames.size());
  for (std::size_t i = 0; i < a.frames.size(); ++i) {
    EXPECT_EQ(a.frames[i].T_world_cam.matrix(), b.frames[i].T_world_cam.matrix());
    EXPECT_EQ(a.frames[i].matched, b.frames[i].matched);
  }
}

TEST(StereoVo, BadInputIsAnError) {
  const PinholeCamera cam = PinholeCamera::from_spec(CameraSpec{});
  StereoVoConfig c = vo_config(cam, StereoRig{});
  auto vo = StereoVo::create(c);
  ASSERT_TRUE(vo.has_value());
  const cv::Mat img(cam.height_px, cam.width_px, CV_8UC1, cv::Scalar(128));
  EXPECT_EQ(vo->process(img, img, 0.0).error().code, ErrorCode::kNotConfigured);
  Eigen::Isometry3d nan_pose = Eigen::Isometry3d::Identity();
  nan_pose(0, 3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(vo->reset(nan_pose).has_value());
  ASSERT_TRUE(vo->reset(Eigen::Isometry3d::Identity()).has_value());
  EXPECT_FALSE(vo->process(cv::Mat(), img, 0.0).has_value());
  EXPECT_FALSE(vo->process(img, cv::Mat(10, 10, CV_8UC1), 0.0).has_value());
  EXPECT_FALSE(vo->process(cv::Mat(cam.height_px, cam.width_px, CV_32FC1), img, 0.0).has_value());
  EXPECT_FALSE(vo->process(img, img, std::numeric_limits<double>::quiet_NaN()).has_value());
  ASSERT_TRUE(vo->process(img, img, 1.0).has_value());
  EXPECT_FALSE(vo->process(img, img, 1.0).has_value());  // time must increase
  c.min_inliers = 2;
  EXPECT_FALSE(StereoVo::create(c).has_value());
  c = vo_config(cam, StereoRig{});
  c.baseline_m = 0;
  EXPECT_FALSE(StereoVo::create(c).has_value());
}

}  // namespace
}  // namespace apace

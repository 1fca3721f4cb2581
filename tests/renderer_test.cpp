// hil/ renderer: pinhole projection of known 3D points (depth edges at the predicted pixels),
// depth image consistency, textures, fresh noise, determinism, bad input, the rasteriser
// against the ray-casting reference, and motion blur.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "apace/hil/renderer.hpp"
#include "support/render_scenes.hpp"

namespace apace {
namespace {

using testing::body_pose;
using testing::box;

class RendererTest : public ::testing::Test {
 protected:
  void SetUp() override {
    scene_ = testing::bare_room({-10, -10, 0}, {10, 10, 5});
    scene_.obstacles.push_back(box({4.0, 0.0, 1.5}, {1.0, 1.0, 1.0}, Texture::kRich));
    cam_ = PinholeCamera::from_spec(scene_.camera);
    auto r = Renderer::create(scene_, cam_, RenderConfig{});
    ASSERT_TRUE(r.has_value()) << r.error().message;
    renderer_ = std::make_unique<Renderer>(std::move(*r));
  }
  Scenario scene_;
  PinholeCamera cam_;
  std::unique_ptr<Renderer> renderer_;
  StereoRig rig_;
};

TEST_F(RendererTest, IntrinsicsFromFieldOfView) {
  // 86 x 57 deg at 640 x 480: non-square pixels (EVALUATION-NOTES).
  EXPECT_NEAR(cam_.fx, 320.0 / std::tan(43.0 * M_PI / 180.0), 1e-9);
  EXPECT_NEAR(cam_.fy, 240.0 / std::tan(28.5 * M_PI / 180.0), 1e-9);
  EXPECT_NEAR(cam_.fx, 343.2, 0.1);
  EXPECT_NEAR(cam_.fy, 442.1, 0.1);
}

// The box's front face (x = 3.5, perpendicular to the optical axis) projects to a rectangle
// whose corners the pinhole model predicts; the depth image switches from the far wall to the
// box exactly at those pixels (within 1 px) on every row and column through the face.
TEST_F(RendererTest, BoxCornersLandOnPinholePixels) {
  const Eigen::Isometry3d T_wc = body_pose({0.0, 0.2, 1.4}, 0.0) * rig_.T_body_left();
  cv::Mat gray, depth;
  ASSERT_TRUE(renderer_->render(T_wc, nullptr, &gray, &depth).has_value());
  const Eigen::Isometry3d T_cw = T_wc.inverse();
  const Eigen::Vector2d lo = cam_.project(T_cw * Eigen::Vector3d(3.5, 0.5, 2.0));   // top-left in the image
  const Eigen::Vector2d hi = cam_.project(T_cw * Eigen::Vector3d(3.5, -0.5, 1.0));  // bottom-right
  ASSERT_LT(lo.x(), hi.x());
  ASSERT_LT(lo.y(), hi.y());
  const double z_box = (T_cw * Eigen::Vector3d(3.5, 0.0, 1.5)).z();
  const auto on_box = [&](int u, int v) { return std::abs(depth.at<float>(v, u) - z_box) < 1e-3; };
  int rows_checked = 0;
  for (int v = static_cast<int>(std::ceil(lo.y())) + 1; v < hi.y() - 1; v += 7) {
    int first = -1, last = -1;
    for (int u = 0; u < cam_.width_px; ++u) {
      if (on_box(u, v)) {
        if (first < 0) first = u;
        last = u;
      }
    }
    ASSERT_GE(first, 0);
    EXPECT_NEAR(first, lo.x(), 1.0) << "row " << v;
    EXPECT_NEAR(last, hi.x(), 1.0) << "row " << v;
    ++rows_checked;
  }
  int cols_checked = 0;
  for (int u = static_cast<int>(std::ceil(lo.x())) + 1; u < hi.x() - 1; u += 7) {
    int first = -1, last = -1;
    for (int v = 0; v < cam_.height_px; ++v) {
      if (on_box(u, v)) {
        if (first < 0) first = v;
        last = v;
      }
    }
    ASSERT_GE(first, 0);
    EXPECT_NEAR(first, lo.y(), 1.0) << "column " << u;
    EXPECT_NEAR(last, hi.y(), 1.0) << "column " << u;
    ++cols_checked;
  }
  EXPECT_GT(rows_checked, 5);
  EXPECT_GT(cols_checked, 5);
}

// From tilted and turned cameras, known points on the box's faces project (pinhole) to
// pixels whose rendered depth is the point's own depth, i.e. the renderer sees the point there.
TEST_F(RendererTest, KnownPointsProjectWhereTheRendererSeesThem) {
  const Eigen::Isometry3d poses[] = {body_pose({0.5, -1.0, 1.2}, 0.3, 0.15), body_pose({1.0, 1.5, 2.0}, -0.4, -0.2),
                                     body_pose({2.0, 0.0, 1.5}, 0.0, 0.3)};
  int checked = 0;
  for (const auto& T_wb : poses) {
    const Eigen::Isometry3d T_wc = T_wb * rig_.T_body_left();
    const Eigen::Isometry3d T_cw = T_wc.inverse();
    cv::Mat gray, depth;
    ASSERT_TRUE(renderer_->render(T_wc, nullptr, &gray, &depth).has_value());
    // Points on the -x face (facing the cameras), away from its edges.
    for (double y = -0.4; y <= 0.41; y += 0.2) {
      for (double z = 1.1; z <= 1.91; z += 0.2) {
        const Eigen::Vector3d pc = T_cw * Eigen::Vector3d(3.5, y, z);
        ASSERT_GT(pc.z(), 0.0);
        const Eigen::Vector2d uv = cam_.project(pc);
        const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
        if (u < 1 || v < 1 || u >= cam_.width_px - 1 || v >= cam_.height_px - 1) continue;
        // Depth at the pixel centre differs from the point's by at most the face's depth
        // change over half a pixel diagonal.
        const double d = depth.at<float>(v, u);
        const double slope = (std::abs(depth.at<float>(v, u + 1) - depth.at<float>(v, u - 1)) +
                              std::abs(depth.at<float>(v + 1, u) - depth.at<float>(v - 1, u))) * 0.5;
        EXPECT_NEAR(d, pc.z(), 1e-3 + slope) << "pixel " << u << "," << v;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 40);
}

TEST_F(RendererTest, DepthBackProjectsOntoTheRoomWalls) {
  // No box in view (looking -x): every pixel's back-projected point lies on a room face.
  const Eigen::Isometry3d T_wc = body_pose({0.0, 0.0, 1.5}, M_PI, 0.1) * rig_.T_body_left();
  cv::Mat gray, depth;
  ASSERT_TRUE(renderer_->render(T_wc, nullptr, &gray, &depth).has_value());
  for (int v = 0; v < cam_.height_px; v += 13) {
    for (int u = 0; u < cam_.width_px; u += 11) {
      const double z = depth.at<float>(v, u);
      const Eigen::Vector3d p = T_wc * Eigen::Vector3d((u - cam_.cx) * z / cam_.fx, (v - cam_.cy) * z / cam_.fy, z);
      const double to_face = std::min({std::abs(p.x() + 10), std::abs(p.x() - 10), std::abs(p.y() + 10),
                                       std::abs(p.y() - 10), std::abs(p.z()), std::abs(p.z() - 5)});
      EXPECT_LT(to_face, 2e-3 * z) << u << "," << v;
    }
  }
}

TEST_F(RendererTest, TexturesAndFreshNoise) {
  const Eigen::Isometry3d T_wc = body_pose({2.0, 0.0, 1.5}, 0.0) * rig_.T_body_left();
  RenderConfig cfg;
  cfg.noise_sigma = 3.0;
  auto r = Renderer::create(scene_, cam_, cfg);
  ASSERT_TRUE(r.has_value());
  Rng rng(7);
  cv::Mat a, b, depth;
  ASSERT_TRUE(r->render(T_wc, &rng, &a, &depth).has_value());
  ASSERT_TRUE(r->render(T_wc, &rng, &b, nullptr).has_value());
  // The box face (centre of the image) is rich: high contrast.
  cv::Scalar mean, sd;
  cv::meanStdDev(a(cv::Rect(280, 200, 80, 80)), mean, sd);
  EXPECT_GT(sd[0], 25.0);
  // A bare wall (the floor below the box, close): the image noise only; fresh per image.
  cv::Mat da, db;
  a(cv::Rect(20, 440, 100, 30)).convertTo(da, CV_32F);
  b(cv::Rect(20, 440, 100, 30)).convertTo(db, CV_32F);
  cv::meanStdDev(da - db, mean, sd);
  EXPECT_NEAR(sd[0], std::sqrt(2.0) * 3.0, 0.6);  // two independent noise draws
  cv::meanStdDev(da, mean, sd);
  EXPECT_LT(sd[0], 4.5);
  // Same seed: the same image, bit for bit; parallel rows give the same image too.
  Rng r1(11), r2(11);
  cv::Mat c1, c2;
  ASSERT_TRUE(r->render(T_wc, &r1, &c1, nullptr).has_value());
  cfg.parallel = true;
  auto rp = Renderer::create(scene_, cam_, cfg);
  ASSERT_TRUE(rp.has_value());
  ASSERT_TRUE(rp->render(T_wc, &r2, &c2, nullptr).has_value());
  EXPECT_EQ(cv::countNonZero(c1 != c2), 0);
}

TEST_F(RendererTest, GridTextureIsACheckerboardOfTheStatedCell) {
  const Renderer::Texture2D g = make_grid_texture(0.1, 512);
  ASSERT_EQ(g.levels.front().cols, 512);
  EXPECT_NEAR(g.texel_m * 32, 0.1, 1e-12);
  EXPECT_EQ(g.levels.back().cols, 1);
  EXPECT_NEAR(g.levels.back().at<float>(0, 0), (40 + 215) / 2.0 / 255.0, 1e-3);  // the mip chain's mean
}

TEST_F(RendererTest, BadInputIsAnError) {
  cv::Mat g, d;
  Eigen::Isometry3d nan_pose = Eigen::Isometry3d::Identity();
  nan_pose.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(renderer_->render(nan_pose, nullptr, &g, &d).has_value());
  Eigen::Isometry3d outside = Eigen::Isometry3d::Identity();
  outside.translation() = Eigen::Vector3d(20, 0, 1);
  EXPECT_FALSE(renderer_->render(outside, nullptr, &g, &d).has_value());
  EXPECT_FALSE(renderer_->render(body_pose({0, 0, 1}, 0), nullptr, nullptr, &d).has_value());
  PinholeCamera bad = cam_;
  bad.fx = -1;
  EXPECT_FALSE(Renderer::create(scene_, bad, RenderConfig{}).has_value());
  RenderConfig bad_cfg;
  bad_cfg.exposure = 0;
  EXPECT_FALSE(Renderer::create(scene_, cam_, bad_cfg).has_value());
}

// The rasteriser against the per-pixel ray caster it replaced, on paper_room views along the
// evaluation flights (open views, beside the grid box, close to the pile's faces and edges,
// tilted): the same surface and depth everywhere but on silhouette pixels, and nearly the
// same image.
TEST(RendererReference, RasterisedViewsMatchTheRayCaster) {
  auto sc = load_scenario(std::string(APACE_SOURCE_DIR) + "/scenarios/paper_room.yaml");
  ASSERT_TRUE(sc.has_value()) << sc.error().message;
  const PinholeCamera cam = PinholeCamera::from_spec(sc->camera);
  RenderConfig ref_cfg;
  ref_cfg.ray_cast_reference = true;
  auto fast = Renderer::create(*sc, cam, RenderConfig{});
  auto ref = Renderer::create(*sc, cam, ref_cfg);
  ASSERT_TRUE(fast.has_value() && ref.has_value());
  const StereoRig rig;
  const Eigen::Isometry3d poses[] = {
      body_pose({-9.0, 0.0, 1.3}, 0.0),           body_pose({-5.0, -0.6, 1.3}, -0.8),
      body_pose({-2.0, -1.4, 1.3}, 0.6),          body_pose({-1.0, -1.25, 1.2}, 1.3, 0.1),  // 0.25 m from the pile
      body_pose({1.5, -1.0, 1.6}, 2.3, -0.2),     body_pose({-1.7, -0.2, 1.9}, 0.2, 0.25),  // edge of the pile, close
      body_pose({4.4, -1.5, 0.9}, -0.3, 0.3),     body_pose({7.0, 0.0, 1.3}, 0.0)};
  for (const auto& T_wb : poses) {
    const Eigen::Isometry3d T_wc = T_wb * rig.T_body_left();
    cv::Mat g1, d1, g2, d2;
    ASSERT_TRUE(fast->render(T_wc, nullptr, &g1, &d1).has_value());
    ASSERT_TRUE(ref->render(T_wc, nullptr, &g2, &d2).has_value());
    int depth_differs = 0;
    for (int v = 0; v < cam.height_px; ++v) {
      for (int u = 0; u < cam.width_px; ++u) {
        const float a = d1.at<float>(v, u), b = d2.at<float>(v, u);
        ASSERT_TRUE(std::isfinite(a) && a > 0.0f);
        if (std::abs(a - b) > 1e-5f * b) ++depth_differs;
      }
    }
    cv::Mat diff;
    cv::absdiff(g1, g2, diff);
    const double mean_abs = cv::mean(diff)[0];
    const double share = static_cast<double>(depth_differs) / (cam.width_px * cam.height_px);
    std::printf("pose (%.2f, %.2f, %.2f): depth differs on %.3f %% of the pixels, mean |grey difference| %.3f\n",
                T_wb.translation().x(), T_wb.translation().y(), T_wb.translation().z(), 100.0 * share, mean_abs);
    EXPECT_LT(share, 2e-3) << "pose " << T_wb.translation().transpose();  // silhouette pixels only
    EXPECT_LT(mean_abs, 0.3) << "pose " << T_wb.translation().transpose();
  }
}

TEST_F(RendererTest, MovingCameraBlursEdgesStillCameraDoesNot) {
  RenderConfig cfg;
  cfg.blur_subframes = 8;
  auto r = Renderer::create(scene_, cam_, cfg);
  ASSERT_TRUE(r.has_value());
  // The box's front face 3.5 m ahead; its vertical edges and texture move sideways.
  const Eigen::Isometry3d T0 = body_pose({0.0, 0.2, 1.4}, 0.0) * rig_.T_body_left();
  Eigen::Isometry3d T1 = body_pose({0.0, 0.0, 1.4}, 0.0) * rig_.T_body_left();  // 0.2 m: ~20 px of image motion
  const auto sharpness = [](const cv::Mat& g) {  // mean |horizontal gradient| over the box face
    cv::Mat f;
    g(cv::Rect(240, 160, 160, 160)).convertTo(f, CV_32F);
    cv::Mat dx = f.colRange(1, f.cols) - f.colRange(0, f.cols - 1);
    return cv::mean(cv::abs(dx))[0];
  };
  cv::Mat sharp, still, blurred, depth_still, depth_sharp, again;
  ASSERT_TRUE(r->render(T0, nullptr, &sharp, &depth_sharp).has_value());
  ASSERT_TRUE(r->render_exposure(T0, T0, nullptr, &still, &depth_still).has_value());
  cv::Mat diff;
  cv::absdiff(sharp, still, diff);
  double max_diff = 0;
  cv::minMaxLoc(diff, nullptr, &max_diff);
  EXPECT_LE(max_diff, 1.0);  // a still camera: the sharp image (up to rounding of the mean)
  EXPECT_EQ(cv::countNonZero(depth_sharp != depth_still), 0);
  Rng n1(5), n2(5);
  ASSERT_TRUE(r->render_exposure(T0, T1, &n1, &blurred, nullptr).has_value());
  ASSERT_TRUE(r->render_exposure(T0, T1, &n2, &again, nullptr).has_value());
  EXPECT_EQ(cv::countNonZero(blurred != again), 0);  // deterministic
  ASSERT_TRUE(r->render_exposure(T0, T1, nullptr, &blurred, nullptr).has_value());
  EXPECT_LT(sharpness(blurred), 0.6 * sharpness(sharp));
  // The box's left edge: a sharp step in the still image, a ramp several pixels wide in
  // the blurred one (the step moves ~20 px during the exposure).
  const Eigen::Isometry3d T_mid = body_pose({0.0, 0.1, 1.4}, 0.0) * rig_.T_body_left();
  cv::Mat mid_depth, blurred_depth;
  ASSERT_TRUE(r->render(T_mid, nullptr, &sharp, &mid_depth).has_value());
  ASSERT_TRUE(r->render_exposure(T0, T1, nullptr, &blurred, &blurred_depth).has_value());
  EXPECT_LT(cv::norm(mid_depth, blurred_depth, cv::NORM_INF), 1e-4);  // depth from the halfway pose
  const int v = cam_.height_px / 2;
  int u_edge = -1;
  for (int u = 1; u < cam_.width_px; ++u) {
    if (mid_depth.at<float>(v, u) < 4.0f && mid_depth.at<float>(v, u - 1) > 4.0f) {
      u_edge = u;
      break;
    }
  }
  ASSERT_GT(u_edge, 20);
  int sharp_ramp = 0, blurred_ramp = 0;  // pixels strictly between the wall's and the box's grey
  const int wall = sharp.at<unsigned char>(v, u_edge - 15);
  for (int u = u_edge - 12; u < u_edge; ++u) {
    if (std::abs(sharp.at<unsigned char>(v, u) - wall) > 3) ++sharp_ramp;
    if (std::abs(blurred.at<unsigned char>(v, u) - wall) > 3) ++blurred_ramp;
  }
  EXPECT_LE(sharp_ramp, 1);
  // 4–6 here depending on rounding (aarch64 contracts a*b+c into FMA, x86-64 does not): the
  // outer sub-frames move the box's grey by only ~1/8 of the contrast.
  EXPECT_GE(blurred_ramp, 3);
  RenderConfig bad = cfg;
  bad.blur_subframes = 0;
  EXPECT_FALSE(Renderer::create(scene_, cam_, bad).has_value());
}

}  // namespace
}  // namespace apace

// hil/ renderer: pinhole projection of known 3D points (depth edges at the predicted pixels),
// depth image consistency, textures, fresh noise, determinism and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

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

}  // namespace
}  // namespace apace

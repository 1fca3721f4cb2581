// The VO's pose covariances: a PnP measurement's covariance agrees with the scatter of PnP
// solutions under 1 px pixel noise (Monte Carlo), a camera rotation moves the body by the
// lever arm, and an unmeasured pose's variance grows by the stated rates.
#include <gtest/gtest.h>

#include <random>

#include <opencv2/calib3d.hpp>

#include "apace/vio/pose_covariance.hpp"

namespace apace {
namespace {

const cv::Mat kK = (cv::Mat_<double>(3, 3) << 343.2, 0, 319.5, 0, 442.1, 239.5, 0, 0, 1);

struct Scene {
  cv::Mat rvec, tvec;  // world -> camera
  std::vector<cv::Point3f> world;
  std::vector<cv::Point2f> exact;
};

Scene make_scene(int points) {
  Scene s;
  s.rvec = (cv::Mat_<double>(3, 1) << 0.1, -0.3, 0.05);
  s.tvec = (cv::Mat_<double>(3, 1) << 0.2, -0.1, 0.5);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0), z(2.0, 6.0);
  cv::Mat R;
  cv::Rodrigues(s.rvec, R);
  while (static_cast<int>(s.world.size()) < points) {
    const double zc = z(rng);
    const cv::Mat pc = (cv::Mat_<double>(3, 1) << u(rng) * zc * 0.8, u(rng) * zc * 0.5, zc);
    const cv::Mat pw = R.t() * (pc - s.tvec);
    s.world.emplace_back(static_cast<float>(pw.at<double>(0)), static_cast<float>(pw.at<double>(1)),
                         static_cast<float>(pw.at<double>(2)));
  }
  cv::projectPoints(s.world, s.rvec, s.tvec, kK, cv::noArray(), s.exact);
  return s;
}

// (camera centre, world-frame rotation vector relative to the true one) of a PnP solution.
Eigen::Matrix<double, 6, 1> error_of(const cv::Mat& rvec, const cv::Mat& tvec, const Scene& s) {
  cv::Mat R, R0;
  cv::Rodrigues(rvec, R);
  cv::Rodrigues(s.rvec, R0);
  const cv::Mat c = -R.t() * tvec, c0 = -R0.t() * s.tvec;
  const cv::Mat D = R.t() * R0;  // R_wc * R_wc0^T
  cv::Mat d;
  cv::Rodrigues(D, d);
  Eigen::Matrix<double, 6, 1> e;
  for (int i = 0; i < 3; ++i) e[i] = c.at<double>(i) - c0.at<double>(i), e[i + 3] = d.at<double>(i);
  return e;
}

TEST(PoseCovariance, PnpCovarianceMatchesTheScatterOfSolutions) {
  const Scene s = make_scene(60);
  std::mt19937 rng(11);
  std::normal_distribution<double> px(0.0, 1.0);
  constexpr int kTrials = 400;
  Eigen::Matrix<double, 6, 6> empirical = Eigen::Matrix<double, 6, 6>::Zero();
  PoseCovariance predicted = PoseCovariance::Zero();
  for (int k = 0; k < kTrials; ++k) {
    std::vector<cv::Point2f> noisy = s.exact;
    for (cv::Point2f& p : noisy) p += cv::Point2f(static_cast<float>(px(rng)), static_cast<float>(px(rng)));
    cv::Mat r = s.rvec.clone(), t = s.tvec.clone();
    cv::solvePnPRefineLM(s.world, noisy, kK, cv::noArray(), r, t);
    const auto cov = pnp_pose_covariance(s.world, noisy, kK, r, t, 0.0);
    ASSERT_TRUE(cov.has_value());
    predicted += *cov / kTrials;
    const Eigen::Matrix<double, 6, 1> e = error_of(r, t, s);
    empirical += e * e.transpose() / kTrials;
  }
  // 400 trials: a variance's sampling error is about 7 %; 25 % is a sound margin.
  for (int i = 0; i < 6; ++i) {
    EXPECT_GT(predicted(i, i), 0.0);
    EXPECT_NEAR(empirical(i, i) / predicted(i, i), 1.0, 0.25) << "axis " << i;
  }
  EXPECT_LT((predicted - predicted.transpose()).norm(), 1e-12 * predicted.norm());
}

TEST(PoseCovariance, TheFloorAppliesToExactPixelsAndDegenerateSetsHaveNone) {
  const Scene s = make_scene(30);
  const auto exact = pnp_pose_covariance(s.world, s.exact, kK, s.rvec, s.tvec, 0.5);
  const auto finer = pnp_pose_covariance(s.world, s.exact, kK, s.rvec, s.tvec, 0.25);
  ASSERT_TRUE(exact && finer);
  EXPECT_NEAR((*exact)(0, 0) / (*finer)(0, 0), 4.0, 1e-6);  // variance scales with sigma^2
  const std::vector<cv::Point3f> three(s.world.begin(), s.world.begin() + 3);
  const std::vector<cv::Point2f> px(s.exact.begin(), s.exact.begin() + 3);
  EXPECT_FALSE(pnp_pose_covariance(three, px, kK, s.rvec, s.tvec, 0.5).has_value());
}

TEST(PoseCovariance, ACameraRotationMovesTheBodyByTheLeverArm) {
  PoseCovariance cam = PoseCovariance::Zero();
  cam(5, 5) = 0.01;  // yaw about the map z axis only, (0.1 rad)^2
  Eigen::Isometry3d T_wc = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_cb = Eigen::Isometry3d::Identity();
  T_cb.translation() = Eigen::Vector3d(2.0, 0.0, 0.0);  // body 2 m along the camera's (= map) x
  const PoseCovariance body = body_pose_covariance(cam, T_wc, T_cb);
  EXPECT_NEAR(body(1, 1), 0.01 * 4.0, 1e-12);  // the body moves along y by yaw * 2 m
  EXPECT_NEAR(body(0, 0), 0.0, 1e-12);
  EXPECT_NEAR(body(5, 5), 0.01, 1e-12);
  EXPECT_NEAR(body(1, 5), 0.02, 1e-12);  // and the motion is correlated with the yaw
}

TEST(PoseCovariance, AnUnmeasuredPoseGrowsByTheRates) {
  const PoseCovariance g = grown_pose_covariance(PoseCovariance::Identity() * 0.01, 0.5, 2.0, 1.0);
  EXPECT_NEAR(g(0, 0), 0.01 + 1.0, 1e-12);
  EXPECT_NEAR(g(4, 4), 0.01 + 0.25, 1e-12);
  EXPECT_EQ(grown_pose_covariance(PoseCovariance::Identity(), -1.0, 2.0, 1.0), PoseCovariance::Identity());
}

}  // namespace
}  // namespace apace

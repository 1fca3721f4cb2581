// Relative pose error: zero for a perfect estimate, the drift rate for an estimate that drifts
// linearly with distance, blind to a constant offset, and no segment on a short flight.
#include <gtest/gtest.h>

#include "apace/hil/relative_pose_error.hpp"

namespace apace {
namespace {

Eigen::Isometry3d at(double x, double y, double yaw) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, 1.5);
  return T;
}

// 20 m along x in 0.1 m steps, the body yawing; the estimate scaled by (1 + drift) along x
// and shifted by a constant offset.
std::vector<PoseSample> flight(double drift, const Eigen::Vector3d& offset) {
  std::vector<PoseSample> s;
  for (int k = 0; k <= 200; ++k) {
    const double x = 0.1 * k, yaw = 0.3 * std::sin(0.2 * k);
    PoseSample p;
    p.T_world_body_true = at(x, 0.0, yaw);
    p.T_world_body_est = at(x * (1.0 + drift), 0.0, yaw);
    p.T_world_body_est.translation() += offset;
    s.push_back(p);
  }
  return s;
}

TEST(RelativePoseError, PerfectEstimateHasNone) {
  const RelativePoseError e = relative_pose_error(flight(0.0, Eigen::Vector3d::Zero()), 5.0);
  EXPECT_GT(e.segments, 100);
  EXPECT_NEAR(e.mean_fraction, 0.0, 1e-12);
}

TEST(RelativePoseError, LinearDriftIsItsRateAndAnOffsetIsNotDrift) {
  for (double L : {1.0, 5.0, 10.0}) {
    const RelativePoseError e = relative_pose_error(flight(0.02, Eigen::Vector3d(3.0, -1.0, 0.5)), L);
    EXPECT_GT(e.segments, 0);
    EXPECT_NEAR(e.mean_fraction, 0.02, 1e-9) << L;
    EXPECT_NEAR(e.max_fraction, 0.02, 1e-9) << L;
  }
}

TEST(RelativePoseError, AFlightShorterThanTheSegmentHasNone) {
  EXPECT_EQ(relative_pose_error(flight(0.02, Eigen::Vector3d::Zero()), 25.0).segments, 0);
  EXPECT_EQ(relative_pose_error({}, 1.0).segments, 0);
}

}  // namespace
}  // namespace apace

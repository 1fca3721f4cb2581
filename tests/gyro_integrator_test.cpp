// GyroIntegrator: the rotation between two times from rate samples. A constant rate gives the
// exact rotation; a coning motion (a rate that turns) matches the analytic attitude to
// second order; intervals the samples do not cover, gaps and bad samples give no answer or
// an error; the buffer keeps its capacity and what the next interval needs.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "apace/vio/gyro_integrator.hpp"

namespace apace {
namespace {

double angle_between(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  return Eigen::AngleAxisd(A.transpose() * B).angle();
}

TEST(GyroIntegrator, ConstantRateIsTheExactRotation) {
  GyroIntegrator g;
  const Eigen::Vector3d w(0.3, -0.5, 1.2);
  for (int i = 0; i <= 400; ++i) ASSERT_TRUE(g.add(0.0025 * i, w));
  const auto R = g.rotation(0.1013, 0.8521);  // ends between samples
  ASSERT_TRUE(R.has_value());
  const Eigen::Matrix3d want = Eigen::AngleAxisd(w.norm() * (0.8521 - 0.1013), w.normalized()).toRotationMatrix();
  EXPECT_LT(angle_between(*R, want), 1e-12);
  const auto I = g.rotation(0.5, 0.5);
  ASSERT_TRUE(I.has_value());
  EXPECT_TRUE(I->isIdentity(1e-15));
}

// Body attitude R(t) = Rz(a sin(wt)) Ry(b t): its body rate is R^T dR/dt, sampled at 400 Hz.
Eigen::Matrix3d attitude(double t) {
  return (Eigen::AngleAxisd(0.6 * std::sin(3.0 * t), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(0.8 * t, Eigen::Vector3d::UnitY())).toRotationMatrix();
}
Eigen::Vector3d body_rate(double t) {
  const double h = 1e-6;
  const Eigen::AngleAxisd d(attitude(t - h).transpose() * attitude(t + h));
  return d.angle() * d.axis() / (2 * h);
}

TEST(GyroIntegrator, ATurningRateMatchesTheAttitude) {
  GyroIntegrator g;
  for (int i = 0; i <= 800; ++i) ASSERT_TRUE(g.add(0.0025 * i, body_rate(0.0025 * i)));
  for (const auto& [t0, t1] : {std::pair{0.05, 0.10}, std::pair{0.3, 0.8}, std::pair{0.0, 2.0}}) {
    const auto R = g.rotation(t0, t1);
    ASSERT_TRUE(R.has_value());
    const double err = angle_between(*R, attitude(t0).transpose() * attitude(t1));
    EXPECT_LT(err, 2e-5 * (t1 - t0) + 1e-9) << t0 << " " << t1;  // well under 0.01 deg over 2 s
  }
}

TEST(GyroIntegrator, UncoveredIntervalsAndGapsHaveNoAnswer) {
  GyroIntegrator g(64, 0.05);
  EXPECT_FALSE(g.rotation(0.0, 0.1).has_value());  // empty
  for (int i = 0; i <= 10; ++i) ASSERT_TRUE(g.add(1.0 + 0.01 * i, Eigen::Vector3d(0, 0, 1)));
  EXPECT_TRUE(g.rotation(0.97, 1.13).has_value());   // within max_gap_s of both ends
  EXPECT_FALSE(g.rotation(0.9, 1.05).has_value());   // starts 0.1 s before the first sample
  EXPECT_FALSE(g.rotation(1.05, 1.2).has_value());   // ends 0.1 s after the last
  EXPECT_FALSE(g.rotation(1.05, 1.01).has_value());  // backwards
  ASSERT_TRUE(g.add(1.2, Eigen::Vector3d(0, 0, 1)));  // a 0.1 s gap after 1.1
  EXPECT_FALSE(g.rotation(1.05, 1.15).has_value());
  EXPECT_TRUE(g.rotation(1.0, 1.08).has_value());    // before the gap
}

TEST(GyroIntegrator, BadSamplesAreErrorsAndChangeNothing) {
  GyroIntegrator g;
  ASSERT_TRUE(g.add(1.0, Eigen::Vector3d(0, 0, 1)));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(g.add(1.01, Eigen::Vector3d(nan, 0, 0)).has_value());
  EXPECT_FALSE(g.add(nan, Eigen::Vector3d(0, 0, 1)).has_value());
  EXPECT_FALSE(g.add(1.0, Eigen::Vector3d(0, 0, 1)).has_value());  // not after the previous
  EXPECT_EQ(g.size(), 1u);
}

TEST(GyroIntegrator, CapacityDropsTheOldestAndDiscardKeepsTheBracket) {
  GyroIntegrator g(8, 0.05);
  for (int i = 0; i < 20; ++i) ASSERT_TRUE(g.add(0.01 * i, Eigen::Vector3d(0, 0, 1)));
  EXPECT_EQ(g.size(), 8u);
  EXPECT_FALSE(g.rotation(0.0, 0.19).has_value());  // 0.0 .. 0.11 were dropped (0.12 > 0.05 late)
  EXPECT_TRUE(g.rotation(0.12, 0.19).has_value());
  g.discard_before(0.155);
  EXPECT_EQ(g.size(), 5u);  // 0.15 (the sample at or before 0.155) .. 0.19
  const auto R = g.rotation(0.155, 0.19);
  ASSERT_TRUE(R.has_value());
  EXPECT_NEAR(Eigen::AngleAxisd(*R).angle(), 0.035, 1e-12);
}

}  // namespace
}  // namespace apace

// The IMU costs of the VO's window: zero at the true states of a known trajectory (within the
// discretisation), far from zero for a velocity off by 1 cm/s, the first-order bias correction
// absorbing a true bias, Jacobians against finite differences (Ceres's GradientChecker), the
// random walk's weight, and the sample buffer's coverage rule and interpolation.
#include <gtest/gtest.h>

#include <ceres/gradient_checker.h>
#include <ceres/manifold.h>

#include <array>
#include <cmath>

#include "apace/vio/imu_factor.hpp"
#include "apace/vio/imu_sample_buffer.hpp"
#include "support/imu_trajectory.hpp"

namespace apace {
namespace {

using testing::body_pose;
using testing::body_velocity;
using testing::forward_camera_in_body;
using testing::kGravityWorld;

struct State {
  Eigen::Quaterniond q_cw;
  Eigen::Vector3d t_cw, v;
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
};

State true_state(double t, const ImuBias& bias = {}) {
  const Eigen::Isometry3d T_cw = (body_pose(t) * forward_camera_in_body()).inverse();
  State s{Eigen::Quaterniond(T_cw.linear()), T_cw.translation(), body_velocity(t)};
  s.b << bias.accel_mps2, bias.gyro_radps;
  return s;
}

ImuExtrinsics extrinsics() {
  const Eigen::Isometry3d T = forward_camera_in_body();
  return {T.linear(), T.translation()};
}

ImuPreintegration preintegrate(double t0, double t1, const ImuBias& true_bias, const ImuBias& lin_bias = {}) {
  auto pre = ImuPreintegration::create(ImuPreintegrationNoise{}, lin_bias);
  EXPECT_TRUE(pre.has_value());
  for (const auto& s : testing::imu_samples(t0, t1, 400.0, true_bias)) EXPECT_TRUE(pre->integrate(s.t, s.accel, s.gyro).has_value());
  return std::move(*pre);
}

Eigen::Matrix<double, 9, 1> evaluate(const ceres::CostFunction& cost, State& i, State& j) {
  std::array<const double*, 7> blocks{i.q_cw.coeffs().data(), i.t_cw.data(), i.v.data(), i.b.data(),
                                      j.q_cw.coeffs().data(), j.t_cw.data(), j.v.data()};
  Eigen::Matrix<double, 9, 1> r;
  EXPECT_TRUE(cost.Evaluate(blocks.data(), r.data(), nullptr));
  return r;
}

TEST(ImuFactor, VanishesAtTheTrueStatesAndNotOneCentimetrePerSecondAway) {
  const auto cost = make_imu_cost(preintegrate(0.4, 0.6, {}), extrinsics(), kGravityWorld);
  ASSERT_NE(cost, nullptr);
  State i = true_state(0.4), j = true_state(0.6);
  const double at_truth = evaluate(*cost, i, j).norm();
  j.v.x() += 0.01;
  const double off = evaluate(*cost, i, j).norm();
  std::printf("[ imu ] whitened residual at the truth %.3g, with v_j off by 1 cm/s %.3g\n", at_truth, off);
  EXPECT_LT(at_truth, 0.1);  // in sigmas of the preintegration's noise
  EXPECT_GT(off, 5.0);
}

TEST(ImuFactor, TheFirstOrderBiasCorrectionAbsorbsATrueBias) {
  ImuBias bias;
  bias.accel_mps2 = {0.05, -0.04, 0.03};
  bias.gyro_radps = {0.004, -0.003, 0.005};
  const auto cost = make_imu_cost(preintegrate(0.2, 0.4, bias), extrinsics(), kGravityWorld);
  ASSERT_NE(cost, nullptr);
  State i = true_state(0.2, bias), j = true_state(0.4, bias);
  const double with_bias = evaluate(*cost, i, j).norm();
  i.b.setZero();
  const double without = evaluate(*cost, i, j).norm();
  std::printf("[ imu ] residual with the true bias %.3g, with zero bias %.3g\n", with_bias, without);
  EXPECT_LT(with_bias, 0.1);
  EXPECT_GT(without, 5.0);
}

TEST(ImuFactor, JacobiansMatchFiniteDifferences) {
  const auto cost = make_imu_cost(preintegrate(1.0, 1.25, {}), extrinsics(), kGravityWorld);
  ASSERT_NE(cost, nullptr);
  State i = true_state(1.0), j = true_state(1.25);
  // Away from the solution, so that every term has a slope.
  i.t_cw += Eigen::Vector3d(0.02, -0.01, 0.03);
  j.q_cw = Eigen::Quaterniond(Eigen::AngleAxisd(0.02, Eigen::Vector3d(1, 2, 3).normalized())) * j.q_cw;
  i.v += Eigen::Vector3d(0.1, 0.05, -0.05);
  i.b << 0.02, -0.03, 0.01, 0.002, 0.001, -0.003;
  ceres::EigenQuaternionManifold quaternion;
  const std::vector<const ceres::Manifold*> manifolds{&quaternion, nullptr, nullptr, nullptr, &quaternion, nullptr, nullptr};
  ceres::NumericDiffOptions options;
  ceres::GradientChecker checker(cost.get(), &manifolds, options);
  std::array<const double*, 7> blocks{i.q_cw.coeffs().data(), i.t_cw.data(), i.v.data(), i.b.data(),
                                      j.q_cw.coeffs().data(), j.t_cw.data(), j.v.data()};
  ceres::GradientChecker::ProbeResults results;
  checker.Probe(blocks.data(), 1e-6, &results);
  ASSERT_TRUE(results.return_value);
  // Compared per block against its largest entry: Probe's per-entry relative error fails on
  // structural zeros (1e-12 against 1e-11 of numerical noise, where the block's scale is 1e3).
  ASSERT_EQ(results.local_jacobians.size(), 7u);
  for (std::size_t b = 0; b < 7; ++b) {
    const Eigen::MatrixXd& analytic = results.local_jacobians[b];
    const Eigen::MatrixXd& numeric = results.local_numeric_jacobians[b];
    const double scale = std::max(1.0, analytic.cwiseAbs().maxCoeff());
    EXPECT_LT((analytic - numeric).cwiseAbs().maxCoeff(), 1e-6 * scale) << "block " << b << "\n" << analytic << "\n" << numeric;
    EXPECT_GT(analytic.cwiseAbs().maxCoeff(), 1.0) << "block " << b;  // a slope to compare
  }
}

TEST(ImuFactor, TheBiasWalkWeighsTheChangeByItsSigmaOverTheInterval) {
  const auto walk = make_bias_walk_cost(0.25, 4e-4, 2e-5);
  Eigen::Matrix<double, 6, 1> bi = Eigen::Matrix<double, 6, 1>::Zero(), bj = bi;
  bj << 4e-4 * 0.5, 0, 0, 0, 0, -2e-5 * 0.5;  // one sigma each over sqrt(0.25 s)
  const double* blocks[2] = {bi.data(), bj.data()};
  Eigen::Matrix<double, 6, 1> r;
  ASSERT_TRUE(walk->Evaluate(blocks, r.data(), nullptr));
  EXPECT_NEAR(r[0], 1.0, 1e-9);
  EXPECT_NEAR(r[5], -1.0, 1e-9);
  EXPECT_NEAR(r.segment<4>(1).norm(), 0.0, 1e-12);
  const auto prior = make_bias_prior_cost(0.1, 0.01);
  const double* b[1] = {bj.data()};
  ASSERT_TRUE(prior->Evaluate(b, r.data(), nullptr));
  EXPECT_NEAR(r[0], 4e-4 * 0.5 / 0.1, 1e-12);
}

TEST(ImuSampleBuffer, PreintegratesAnIntervalBetweenSamplesAsTheDenseTruthDoes) {
  ImuSampleBuffer buffer(256);
  for (const auto& s : testing::imu_samples(0.0, 0.5, 400.0, {})) ASSERT_TRUE(buffer.add(s.t, s.accel, s.gyro).has_value());
  // Ends off the sample grid: interpolated there.
  const auto pre = buffer.preintegrate(0.1013, 0.3047, ImuPreintegrationNoise{}, {});
  ASSERT_TRUE(pre.has_value());
  EXPECT_NEAR(pre->dt_s(), 0.3047 - 0.1013, 1e-12);
  const auto cost = make_imu_cost(*pre, extrinsics(), kGravityWorld);
  ASSERT_NE(cost, nullptr);
  State i = true_state(0.1013), j = true_state(0.3047);
  EXPECT_LT(evaluate(*cost, i, j).norm(), 1.0);
  // Not covered: before the samples, past them by more than the gap, or an empty interval.
  EXPECT_FALSE(buffer.preintegrate(0.4, 0.6, ImuPreintegrationNoise{}, {}).has_value());
  EXPECT_FALSE(buffer.preintegrate(0.3, 0.3, ImuPreintegrationNoise{}, {}).has_value());
  buffer.discard_before(0.2);
  EXPECT_FALSE(buffer.preintegrate(0.1, 0.3, ImuPreintegrationNoise{}, {}).has_value());
  EXPECT_TRUE(buffer.preintegrate(0.2, 0.3, ImuPreintegrationNoise{}, {}).has_value());
}

TEST(ImuSampleBuffer, AGapInsideTheIntervalLeavesItUncovered) {
  ImuSampleBuffer buffer(256, 0.05);
  for (const auto& s : testing::imu_samples(0.0, 0.5, 400.0, {})) {
    if (s.t > 0.2 && s.t < 0.28) continue;  // 80 ms without samples
    ASSERT_TRUE(buffer.add(s.t, s.accel, s.gyro).has_value());
  }
  EXPECT_FALSE(buffer.preintegrate(0.1, 0.3, ImuPreintegrationNoise{}, {}).has_value());
  EXPECT_TRUE(buffer.preintegrate(0.3, 0.45, ImuPreintegrationNoise{}, {}).has_value());
  const double nan = std::nan("");
  EXPECT_FALSE(buffer.add(0.6, {nan, 0, 9.81}, {0, 0, 0}).has_value());
  EXPECT_FALSE(buffer.add(0.5, {0, 0, 9.81}, {0, 0, 0}).has_value());  // not after the last sample
}

}  // namespace
}  // namespace apace

// APACE's yaw-stage perception kernels: the vectorized factors against the scalar visibility
// model, the covisibility term's gradient against finite differences, its decomposition
// against the full model, and no allocation while evaluating.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "apace/core/rng.hpp"
#include "apace/planner/knot_perception.hpp"
#include "apace/planner/yaw_covisibility_term.hpp"
#include "support/alloc_counter.hpp"
#include "support/gradient_check.hpp"

namespace apace {
namespace {

// A gently accelerating, climbing flight along +x with features on walls either side and ahead.
struct Scene {
  FeatureCloud cloud;
  PositionSpline position;
  VisibilityParams params = VisibilityParams::from_fov(86.0 * M_PI / 180.0, 57.0 * M_PI / 180.0, 5.0);
  KnotPerception knots;

  Scene() {
    Rng rng(7);
    std::vector<Eigen::Vector3d> pts;
    for (int i = 0; i < 600; ++i) {
      const double x = rng.uniform(-1.0, 9.0), z = rng.uniform(0.0, 3.0);
      pts.emplace_back(x, rng.uniform01() < 0.5 ? -2.0 : 2.0, z);  // side walls
      pts.emplace_back(9.0, rng.uniform(-2.0, 2.0), rng.uniform(0.0, 3.0));  // end wall
    }
    cloud = *FeatureCloud::build(pts, FeatureCloudConfig{});
    const int n = 14;
    Eigen::Matrix3Xd ctrl(3, n);
    for (int i = 0; i < n; ++i) ctrl.col(i) = Eigen::Vector3d(0.05 * i * i, 0.1 * std::sin(0.5 * i), 1.2 + 0.03 * i);
    position = PositionSpline(ctrl, 0.3);
    EXPECT_TRUE(knots.configure(&cloud, params, 32, 256));
    knots.prepare(position);
  }
};

TEST(YawKernels, CandidateVisibilityMatchesTheScalarModel) {
  Scene s;
  const YawFactorConstants k(s.params);
  const int pair = 3;
  const int n = s.knots.pair_size(pair);
  ASSERT_GT(n, 20);
  const std::vector<double> yaws{-2.5, -1.0, -0.2, 0.0, 0.4, 1.3, 3.0};
  const auto nc = static_cast<Eigen::Index>(yaws.size());
  for (int side = 0; side < 2; ++side) {
    Eigen::Matrix3Xd n2(3, nc), n3(3, nc);
    for (Eigen::Index c = 0; c < nc; ++c) {
      const CameraAxes a = camera_axes(s.knots.thrust(pair + side), yaws[static_cast<size_t>(c)]);
      n2.col(c) = a.n2;
      n3.col(c) = a.n3;
    }
    Eigen::MatrixXd out(n, nc), scratch(n, nc);
    yaw_candidate_visibility(k, s.knots.pair_bearings(pair, side), s.knots.pair_v1(pair, side), n2, n3, out, scratch);
    const auto ids = s.knots.pair_features(pair);
    for (Eigen::Index c = 0; c < nc; ++c) {
      const CameraAxes a = camera_axes(s.knots.thrust(pair + side), yaws[static_cast<size_t>(c)]);
      for (int q = 0; q < n; ++q) {
        const double expected =
            visibility_factors(s.params, a, s.knots.knot_position(pair + side), s.knots.feature(ids[q])).v();
        ASSERT_NEAR(out(q, c), expected, 1e-12 + 1e-9 * expected) << "side " << side << " candidate " << c;
      }
    }
  }
}

std::vector<double> yaw_control_points(int n, double offset) {
  std::vector<double> xi(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) xi[static_cast<size_t>(i)] = offset + 0.15 * i - 0.01 * i * i;
  return xi;
}

std::vector<double> knot_yaws(const std::vector<double>& xi, double dt) {
  const Eigen::Vector3d w = knot_weights(0, dt);
  std::vector<double> psi;
  for (size_t i = 0; i + 2 < xi.size(); ++i) psi.push_back(w[0] * xi[i] + w[1] * xi[i + 1] + w[2] * xi[i + 2]);
  return psi;
}

TEST(YawCovisibilityTerm, GradientMatchesFiniteDifferences) {
  Scene s;
  YawCovisibilityTerm term;
  ASSERT_TRUE(term.configure(&s.knots));
  const double dt = s.position.dt();
  const int n = static_cast<int>(s.position.control_points().cols());
  for (const double offset : {-0.6, 0.0, 0.9}) {
    const std::vector<double> xi = yaw_control_points(n, offset);
    term.fix_constants(knot_yaws(xi, dt));
    ASSERT_GT(term.active_features(), 0);
    // Check away from the fixed point too, where v3 is off its primitive value.
    std::vector<double> x = xi;
    for (size_t i = 0; i < x.size(); ++i) x[i] += 0.2 * std::sin(1.7 * static_cast<double>(i));
    std::vector<double> grad(x.size(), 0.0);
    term.evaluate(x, dt, grad);
    const auto f = [&](const std::vector<double>& v) { return term.evaluate(v, dt, {}); };
    const std::vector<double> numeric = testing::numeric_gradient(f, x, 1e-6);
    EXPECT_LT(testing::max_gradient_error(grad, numeric, 1e-3), 1e-5) << "offset " << offset;
  }
}

TEST(YawCovisibilityTerm, AtTheFixedYawsItIsTheFullModelsCovisibility) {
  Scene s;
  YawCovisibilityTerm term;
  ASSERT_TRUE(term.configure(&s.knots));
  const double dt = s.position.dt();
  const std::vector<double> xi = yaw_control_points(static_cast<int>(s.position.control_points().cols()), 0.0);
  const std::vector<double> psi = knot_yaws(xi, dt);
  term.fix_constants(psi);
  const double full = term.covisibility(psi);
  ASSERT_GT(full, 1.0);
  // Only features with c < kMinWeight are left out, each worth less than kMinWeight.
  EXPECT_NEAR(-term.evaluate(xi, dt, {}), full, 1e-9 * full + YawCovisibilityTerm::kMinWeight * 256 * 12);
}

TEST(YawCovisibilityTerm, FacingAwayKeepsFewerFeaturesAndSeesLess) {
  Scene s;
  YawCovisibilityTerm term;
  ASSERT_TRUE(term.configure(&s.knots));
  const double dt = s.position.dt();
  const int n = static_cast<int>(s.position.control_points().cols());
  const std::vector<double> forward = yaw_control_points(n, 0.0);
  std::vector<double> backward = forward;
  for (double& v : backward) v += M_PI;
  term.fix_constants(knot_yaws(forward, dt));
  const int kept_forward = term.active_features();
  const double seen_forward = -term.evaluate(forward, dt, {});
  term.fix_constants(knot_yaws(backward, dt));
  EXPECT_LT(term.active_features(), kept_forward);
  EXPECT_LT(-term.evaluate(backward, dt, {}), 0.5 * seen_forward);
}

TEST(YawCovisibilityTerm, EvaluationAllocatesNothing) {
  Scene s;
  YawCovisibilityTerm term;
  ASSERT_TRUE(term.configure(&s.knots));
  const double dt = s.position.dt();
  const std::vector<double> xi = yaw_control_points(static_cast<int>(s.position.control_points().cols()), 0.2);
  const std::vector<double> psi = knot_yaws(xi, dt);
  std::vector<double> grad(xi.size(), 0.0);
  double sink = 0.0;
  const testing::AllocationCounter counter;
  s.knots.prepare(s.position);
  term.fix_constants(psi);
  for (int r = 0; r < 5; ++r) sink += term.evaluate(xi, dt, grad);
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace apace

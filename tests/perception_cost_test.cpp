// APACE stage-1 perception terms: the fixed feature sets J_i (vs brute force, capacity,
// errors), f_vc and f_para gradients w.r.t. all control points vs finite differences (sets
// fixed by one prepare() at the start), no heap allocation in prepare()/evaluate(), zero
// cost without features, and the qualitative behaviour the paper describes.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <vector>

#include "apace/bspline/uniform_bspline.hpp"
#include "apace/core/rng.hpp"
#include "apace/features/feature_cloud.hpp"
#include "apace/perception_cost/parallax_cost.hpp"
#include "apace/perception_cost/vertical_covisibility_cost.hpp"
#include "apace/visibility/angles.hpp"
#include "apace/visibility/camera_axes.hpp"
#include "support/alloc_counter.hpp"
#include "support/cost_term_eval.hpp"
#include "support/gradient_check.hpp"

namespace apace {
namespace {

using testing::max_gradient_error;
using testing::numeric_gradient;
constexpr double kPi = std::numbers::pi;

// A wiggly spline from (0, 0, 1.5) towards +x, about `step` metres per knot.
Eigen::Matrix3Xd random_ctrl(Rng& rng, int n, double step, double jitter) {
  Eigen::Matrix3Xd q(3, n);
  for (int i = 0; i < n; ++i) {
    q.col(i) = Eigen::Vector3d(step * i, 0.0, 1.5) +
               jitter * Eigen::Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
  }
  return q;
}

// Straight level flight along +x at constant speed: zero acceleration, n1 = +z everywhere.
Eigen::Matrix3Xd straight_ctrl(int n, double step, double y, double z) {
  Eigen::Matrix3Xd q(3, n);
  for (int i = 0; i < n; ++i) q.col(i) = Eigen::Vector3d(step * i, y, z);
  return q;
}

FeatureCloud cloud_of(const std::vector<Eigen::Vector3d>& pts) {
  auto c = FeatureCloud::build(pts, {});
  EXPECT_TRUE(c);
  return std::move(c).value();
}

std::vector<Eigen::Vector3d> random_features(Rng& rng, int n, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < n; ++i) {
    pts.emplace_back(rng.uniform(lo.x(), hi.x()), rng.uniform(lo.y(), hi.y()), rng.uniform(lo.z(), hi.z()));
  }
  return pts;
}

using testing::eval_term;

double gradient_error(const PositionCostTerm& term, const Eigen::Matrix3Xd& q, double dt) {
  Eigen::Matrix3Xd g;
  eval_term(term, q, dt, &g);
  std::vector<double> x(q.data(), q.data() + q.size());
  const auto f = [&](const std::vector<double>& v) {
    const Eigen::Matrix3Xd qq = Eigen::Map<const Eigen::Matrix3Xd>(v.data(), 3, q.cols());
    return eval_term(term, qq, dt, nullptr);
  };
  const auto num = numeric_gradient(f, x, 1e-6);
  const std::vector<double> ana(g.data(), g.data() + g.size());
  double scale = 1e-6;
  for (double v : num) scale = std::max(scale, 1e-3 * std::abs(v));
  return max_gradient_error(ana, num, scale);
}

template <class Term>
Term configured(const FeatureCloud* cloud, const PerceptionCostConfig& cfg = {}, const VisibilityParams& params = {}) {
  Term t;
  const Status s = t.configure(cloud, params, cfg);
  EXPECT_TRUE(s) << (s ? "" : s.error().message);
  return t;
}

// ---- feature sets ----------------------------------------------------------------------

TEST(PairFeatureSets, MatchBruteForceWithinDepthOfBothKnots) {
  Rng rng(41);
  const auto pts = random_features(rng, 2000, Eigen::Vector3d(-3, -6, -2), Eigen::Vector3d(12, 6, 5));
  const FeatureCloud cloud = cloud_of(pts);
  PairFeatureSets sets;
  ASSERT_TRUE(sets.configure(&cloud, 5.0, 40, 4096));
  const auto q = random_ctrl(rng, 20, 0.5, 0.4);
  const double dt = 0.2;
  ASSERT_TRUE(sets.prepare(q, dt));
  ASSERT_EQ(sets.num_pairs(), 17);
  const PositionSpline spline(q, dt);
  std::size_t total = 0;
  for (int i = 0; i < sets.num_pairs(); ++i) {
    const Eigen::Vector3d p0 = spline.knot(i, 0), p1 = spline.knot(i + 1, 0);
    std::vector<std::int32_t> expect;
    for (std::size_t j = 0; j < cloud.size(); ++j) {
      const Eigen::Vector3d& f = cloud.points()[j];
      if ((f - p0).norm() <= 5.0 && (f - p1).norm() <= 5.0) expect.push_back(static_cast<std::int32_t>(j));
    }
    const auto got = sets.features(i);
    EXPECT_EQ(std::vector<std::int32_t>(got.begin(), got.end()), expect) << "pair " << i;
    total += expect.size();
  }
  EXPECT_EQ(sets.total_features(), total);
  EXPECT_EQ(sets.truncated_pairs(), 0);
  EXPECT_TRUE(sets.features(-1).empty());
  EXPECT_TRUE(sets.features(17).empty());
}

TEST(PairFeatureSets, CapacityTruncationAndErrors) {
  Rng rng(42);
  const auto pts = random_features(rng, 1000, Eigen::Vector3d(-2, -3, 0), Eigen::Vector3d(8, 3, 3));
  const FeatureCloud cloud = cloud_of(pts);
  PairFeatureSets sets;
  EXPECT_EQ(sets.prepare(Eigen::Matrix3Xd::Zero(3, 8), 0.1).error().code, ErrorCode::kNotConfigured);
  EXPECT_EQ(sets.configure(nullptr, 5.0, 10, 10).error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(sets.configure(&cloud, 0.0, 10, 10).error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(sets.configure(&cloud, 5.0, 1, 10).error().code, ErrorCode::kInvalidArgument);
  ASSERT_TRUE(sets.configure(&cloud, 5.0, 10, 16));
  const auto q = random_ctrl(rng, 12, 0.5, 0.2);  // 10 knots: at capacity
  ASSERT_TRUE(sets.prepare(q, 0.1));
  EXPECT_EQ(sets.truncated_pairs(), 9);
  EXPECT_GT(sets.dropped_features(), 100u);
  for (int i = 0; i < sets.num_pairs(); ++i) {
    EXPECT_EQ(sets.features(i).size(), 16u);
    for (std::size_t k = 1; k < 16; ++k) EXPECT_LT(sets.features(i)[k - 1], sets.features(i)[k]);
  }
  EXPECT_EQ(sets.prepare(random_ctrl(rng, 13, 0.5, 0.2), 0.1).error().code, ErrorCode::kCapacityExceeded);
  EXPECT_EQ(sets.num_pairs(), 0) << "a failed prepare leaves no sets";
  EXPECT_EQ(sets.prepare(Eigen::Matrix3Xd::Zero(3, 3), 0.1).error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(sets.prepare(q, 0.0).error().code, ErrorCode::kInvalidArgument);
  Eigen::Matrix3Xd bad = q;
  bad(1, 4) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(sets.prepare(bad, 0.1).error().code, ErrorCode::kInvalidArgument);
}

// ---- gradients -------------------------------------------------------------------------

TEST(VerticalCovisibilityCost, GradientMatchesFiniteDifferences) {
  Rng rng(43);
  for (const FeatureSum sum : {FeatureSum::kTotal, FeatureSum::kPairMean, FeatureSum::kPlanMean}) {
    for (int trial = 0; trial < 6; ++trial) {
      const auto pts = random_features(rng, 400, Eigen::Vector3d(-2, -4, -1), Eigen::Vector3d(8, 4, 5));
      const FeatureCloud cloud = cloud_of(pts);
      PerceptionCostConfig cfg;
      cfg.sum = sum;
      cfg.max_features_per_pair = trial % 2 == 0 ? 512 : 40;  // whole and subsampled sets
      auto term = configured<VerticalCovisibilityCost>(&cloud, cfg);
      const auto q = random_ctrl(rng, 14, 0.5, 0.3);
      const double dt = 0.25;
      ASSERT_TRUE(term.prepare(q, dt));
      ASSERT_GT(term.feature_sets().total_features(), 100u);
      EXPECT_GT(eval_term(term, q, dt, nullptr), 0.0);
      EXPECT_LT(gradient_error(term, q, dt), 1e-4) << "sum " << static_cast<int>(sum) << " trial " << trial;
      const auto d = testing::knot_span_derivative(term, q, dt);  // through the knots' thrust axes
      EXPECT_LT(d.error(), 1e-4) << d.analytic << " vs " << d.numeric;
      EXPECT_NE(d.numeric, 0.0);
    }
  }
}

// The straightforward per-pair definition of f_vc (theta1 by vertical_angle(), both knots'
// angles recomputed for every pair), against which the shared per-knot evaluation is checked.
// prepared_ctrl: the control points given to prepare() (kPlanMean's count is taken there).
double reference_vc(const VerticalCovisibilityCost& term, const PerceptionCostConfig& cfg, const Eigen::Matrix3Xd& q,
                    const Eigen::Matrix3Xd& prepared_ctrl, double dt, Eigen::Matrix3Xd* grad) {
  grad->setZero(3, q.cols());
  const PairFeatureSets& sets = term.feature_sets();
  const auto band = [&](double theta, double* dg) {
    double e = 0.0;
    if (theta > term.upper_rad()) e = theta - term.upper_rad();
    if (theta < term.lower_rad()) e = theta - term.lower_rad();
    *dg = 2.0 * cfg.a1 * e;
    return cfg.a1 * e * e;
  };
  const Eigen::Vector3d wp = knot_weights(0, dt), wa = knot_weights(2, dt);
  const int pairs = std::min(sets.num_pairs(), static_cast<int>(q.cols()) - 3);
  double cost = 0.0;
  for (int i = 0; i < pairs; ++i) {
    const auto ids = sets.features(i);
    if (ids.empty()) continue;
    Eigen::Vector3d p[2], n1[2], gp[2], gn[2];
    Eigen::Matrix3d jac[2];
    for (int s = 0; s < 2; ++s) {
      p[s] = q.middleCols<3>(i + s) * wp;
      n1[s] = thrust_axis(q.middleCols<3>(i + s) * wa, &jac[s]);
      gp[s].setZero();
      gn[s].setZero();
    }
    double sum = 0.0;
    const auto sample = sets.weights(i);
    for (std::size_t m = 0; m < ids.size(); ++m) {
      const Eigen::Vector3d& f = sets.cloud()->points()[static_cast<std::size_t>(ids[m])];
      double g[2], dg[2];
      Eigen::Vector3d dn[2], db[2];
      for (int s = 0; s < 2; ++s) g[s] = band(vertical_angle(n1[s], f - p[s], &dn[s], &db[s]), &dg[s]);
      sum += sample[m] * ((1.0 + g[0]) * (1.0 + g[1]) - 1.0);
      for (int s = 0; s < 2; ++s) {
        const double c = sample[m] * dg[s] * (1.0 + g[1 - s]);
        gn[s] += c * dn[s];
        gp[s] -= c * db[s];
      }
    }
    double scale = 1.0;
    if (cfg.sum != FeatureSum::kTotal) {
      double pair_w = 0.0;
      for (const double w : sample) pair_w += w;
      // kPlanMean: the mean count of features within depth of both knots, brute force.
      double support = 0.0;
      const Eigen::Matrix3Xd& q0 = prepared_ctrl;
      for (int k = 0; k < sets.num_pairs(); ++k) {
        const Eigen::Vector3d a = q0.middleCols<3>(k) * wp, b = q0.middleCols<3>(k + 1) * wp;
        for (const Eigen::Vector3d& f : sets.cloud()->points()) {
          support += (f - a).norm() <= sets.depth_m() && (f - b).norm() <= sets.depth_m();
        }
      }
      scale = cfg.sum == FeatureSum::kPairMean ? 1.0 / pair_w : sets.num_pairs() / support;
    }
    cost += scale * sum;
    if (sum == 0.0) continue;
    for (int s = 0; s < 2; ++s) {
      const Eigen::Vector3d da = jac[s].transpose() * gn[s];
      for (int m = 0; m < 3; ++m) grad->col(i + s + m) += scale * (wp[m] * gp[s] + wa[m] * da);
    }
  }
  return cost;
}

TEST(VerticalCovisibilityCost, SharedKnotEvaluationEqualsThePerPairDefinition) {
  Rng rng(49);
  int compared = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const FeatureSum sum = static_cast<FeatureSum>(trial % 3);
    const int n = 8 + 5 * trial;
    const auto q = random_ctrl(rng, n, 0.4, 0.3 + 0.05 * trial);
    const double dt = 0.1 + 0.02 * trial;
    auto pts = random_features(rng, 150 + 40 * trial, Eigen::Vector3d(-2, -4, -2),
                               Eigen::Vector3d(0.4 * n + 2, 4, 5));
    // A degenerate bearing: a feature exactly at a knot point (b = f - P_2 = 0, computed as
    // the term does). (Features straight along n1 are cone points whose gradient is rounding
    // noise in any implementation, so they are not compared.)
    pts.push_back(q.middleCols<3>(2) * knot_weights(0, dt));
    const FeatureCloud cloud = cloud_of(pts);
    PerceptionCostConfig cfg;
    cfg.sum = sum;
    cfg.max_features_per_pair = trial % 4 == 3 ? 20 : 512;  // also with subsampled sets
    auto term = configured<VerticalCovisibilityCost>(&cloud, cfg);
    ASSERT_TRUE(term.prepare(q, dt));
    // The prepared control points, a moved iterate, and a shorter one (fewer pairs in q).
    Eigen::Matrix3Xd moved = q;
    for (int c = 0; c < n; ++c) moved.col(c) += Eigen::Vector3d(rng.uniform(-0.2, 0.2), 0.0, rng.uniform(-0.3, 0.3));
    const Eigen::Matrix3Xd shorter = moved.leftCols(n - 2);
    for (const Eigen::Matrix3Xd* x : {&q, static_cast<const Eigen::Matrix3Xd*>(&moved), &shorter}) {
      Eigen::Matrix3Xd g, g_ref;
      const double f = eval_term(term, *x, dt, &g);
      const double f_ref = reference_vc(term, cfg, *x, q, dt, &g_ref);
      ASSERT_GT(f_ref, 0.0);
      EXPECT_NEAR(f, f_ref, 1e-12 * f_ref) << "trial " << trial;
      const double scale = std::max(1e-300, g_ref.cwiseAbs().maxCoeff());
      EXPECT_LT((g - g_ref).cwiseAbs().maxCoeff(), 1e-12 * scale) << "trial " << trial;
      // Repeated evaluations (reusing the scratch) give the same result.
      Eigen::Matrix3Xd g2;
      EXPECT_EQ(eval_term(term, *x, dt, &g2), f);
      EXPECT_EQ(g2, g);
      ++compared;
    }
  }
  EXPECT_EQ(compared, 36);
}

TEST(ParallaxCost, GradientMatchesFiniteDifferences) {
  Rng rng(44);
  for (const FeatureSum sum : {FeatureSum::kTotal, FeatureSum::kPairMean, FeatureSum::kPlanMean}) {
    for (int trial = 0; trial < 6; ++trial) {
      // Features close to a fast path so that many parallax angles exceed rho_thr.
      const auto pts = random_features(rng, 400, Eigen::Vector3d(-1, -1.5, 0.5), Eigen::Vector3d(7, 1.5, 2.5));
      const FeatureCloud cloud = cloud_of(pts);
      PerceptionCostConfig cfg;
      cfg.sum = sum;
      cfg.max_features_per_pair = trial % 2 == 0 ? 512 : 40;
      auto term = configured<ParallaxCost>(&cloud, cfg);
      const auto q = random_ctrl(rng, 14, 0.5, 0.3);
      const double dt = 0.05;  // rho_thr = 20 Hz * 10 deg * 0.05 s = 10 deg
      ASSERT_TRUE(term.prepare(q, dt));
      EXPECT_GT(eval_term(term, q, dt, nullptr), 0.0);
      EXPECT_LT(gradient_error(term, q, dt), 1e-4) << "sum " << static_cast<int>(sum) << " trial " << trial;
      const auto d = testing::knot_span_derivative(term, q, dt);  // through rho_thr = nu rho_max dt
      EXPECT_LT(d.error(), 1e-4) << d.analytic << " vs " << d.numeric;
      EXPECT_LT(d.analytic, 0.0) << "a longer span allows more parallax";
    }
  }
}

TEST(ParallaxCost, WeightsAreFrozenAtPrepareUnlessRefreshed) {
  Rng rng(45);
  const auto pts = random_features(rng, 300, Eigen::Vector3d(-1, -1.5, 0.0), Eigen::Vector3d(7, 1.5, 3.0));
  const FeatureCloud cloud = cloud_of(pts);
  PerceptionCostConfig refresh_cfg;
  refresh_cfg.refresh_parallax_weights = true;
  auto frozen = configured<ParallaxCost>(&cloud);
  auto refreshed = configured<ParallaxCost>(&cloud, refresh_cfg);
  const auto q = random_ctrl(rng, 14, 0.5, 0.3);
  const double dt = 0.05;
  ASSERT_TRUE(frozen.prepare(q, dt));
  ASSERT_TRUE(refreshed.prepare(q, dt));
  // The weights are v1'(theta1) at the first knot of each pair.
  const VisibilityParams params;
  const PositionSpline spline(q, dt);
  for (int i = 0; i < frozen.feature_sets().num_pairs(); ++i) {
    const auto ids = frozen.feature_sets().features(i);
    const auto w = frozen.weights(i);
    ASSERT_EQ(w.size(), ids.size());
    const Eigen::Vector3d n1 = thrust_axis(spline.knot(i, 2));
    for (std::size_t k = 0; k < ids.size(); ++k) {
      const Eigen::Vector3d b = cloud.points()[static_cast<std::size_t>(ids[k])] - spline.knot(i, 0);
      const double s = n1.cross(b).norm() / b.norm();
      EXPECT_NEAR(w[k], 1.0 / (1.0 + std::exp(-params.k1_para * (s - std::sin(params.alpha1_para_rad)))), 1e-9);
    }
  }
  // At the prepared iterate both modes agree (value and gradient).
  Eigen::Matrix3Xd g1, g2;
  EXPECT_NEAR(eval_term(frozen, q, dt, &g1), eval_term(refreshed, q, dt, &g2), 1e-12);
  EXPECT_LT((g1 - g2).cwiseAbs().maxCoeff(), 1e-12);
  // Elsewhere the refreshed weights follow the iterate, the frozen ones do not.
  Eigen::Matrix3Xd moved = q;
  moved.middleCols(4, 4).array() += 0.4;
  EXPECT_NE(eval_term(frozen, moved, dt, nullptr), eval_term(refreshed, moved, dt, nullptr));
}

// ---- allocation and interface ----------------------------------------------------------

TEST(PerceptionCost, PrepareAndEvaluateAllocateNothing) {
  Rng rng(46);
  const auto pts = random_features(rng, 600, Eigen::Vector3d(-2, -4, -1), Eigen::Vector3d(30, 4, 5));
  const FeatureCloud cloud = cloud_of(pts);
  auto vc = configured<VerticalCovisibilityCost>(&cloud);
  auto para = configured<ParallaxCost>(&cloud);
  const auto q = random_ctrl(rng, 65, 0.5, 0.3);
  Eigen::Matrix3Xd g = Eigen::Matrix3Xd::Zero(3, q.cols());
  const ControlPointsView qv(q.data(), 3, q.cols());
  ControlGradView gv(g.data(), 3, g.cols());
  double sum = 0.0;
  const testing::AllocationCounter counter;
  const bool ok = vc.prepare(q, 0.1) && para.prepare(q, 0.1);
  for (int i = 0; i < 100; ++i) sum += vc.evaluate(qv, 0.1, gv) + para.evaluate(qv, 0.1, gv);
  double grad_dt = 0.0;  // with the knot-span derivative, as a free span asks
  for (int i = 0; i < 10; ++i) sum += vc.evaluate(qv, 0.1, gv, &grad_dt) + para.evaluate(qv, 0.1, gv, &grad_dt);
  vc.prepare(qv, 0.1);  // through the PositionCostTerm interface
  para.prepare(qv, 0.1);
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_TRUE(ok);
  EXPECT_GT(sum, 0.0);
}

TEST(PerceptionCost, InterfacePrepareFixesTheSetsAndReportsErrors) {
  Rng rng(47);
  const auto pts = random_features(rng, 300, Eigen::Vector3d(-2, -4, -1), Eigen::Vector3d(8, 4, 5));
  const FeatureCloud cloud = cloud_of(pts);
  auto vc = configured<VerticalCovisibilityCost>(&cloud);
  auto para = configured<ParallaxCost>(&cloud);
  const auto q = random_ctrl(rng, 14, 0.5, 0.3);
  const double dt = 0.1;
  const ControlPointsView qv(q.data(), 3, q.cols());
  EXPECT_EQ(eval_term(vc, q, dt, nullptr), 0.0) << "no sets before prepare";
  for (PositionCostTerm* term : {static_cast<PositionCostTerm*>(&vc), static_cast<PositionCostTerm*>(&para)}) {
    term->prepare(qv, dt);
  }
  EXPECT_EQ(vc.last_prepare_error(), ErrorCode::kOk);
  EXPECT_EQ(para.last_prepare_error(), ErrorCode::kOk);
  VerticalCovisibilityCost direct = configured<VerticalCovisibilityCost>(&cloud);
  ASSERT_TRUE(direct.prepare(q, dt));
  EXPECT_EQ(eval_term(vc, q, dt, nullptr), eval_term(direct, q, dt, nullptr));
  EXPECT_GT(eval_term(vc, q, dt, nullptr), 0.0);

  const Eigen::Matrix3Xd too_long = random_ctrl(rng, 163, 0.1, 0.0);  // 161 knots > 160
  const ControlPointsView lv(too_long.data(), 3, too_long.cols());
  vc.prepare(lv, dt);
  EXPECT_EQ(vc.last_prepare_error(), ErrorCode::kCapacityExceeded);
  EXPECT_EQ(eval_term(vc, too_long, dt, nullptr), 0.0);
  EXPECT_EQ(para.prepare(too_long, dt).error().code, ErrorCode::kCapacityExceeded);

  VerticalCovisibilityCost unconfigured;
  EXPECT_EQ(unconfigured.prepare(q, dt).error().code, ErrorCode::kNotConfigured);
  EXPECT_EQ(eval_term(unconfigured, q, dt, nullptr), 0.0);
  PerceptionCostConfig bad;
  bad.camera_rate_hz = 0.0;
  EXPECT_EQ(para.configure(&cloud, {}, bad).error().code, ErrorCode::kInvalidArgument);
  VisibilityParams bad_params;
  bad_params.depth_m = -1.0;
  EXPECT_EQ(vc.configure(&cloud, bad_params, {}).error().code, ErrorCode::kInvalidArgument);
}

// ---- behaviour -------------------------------------------------------------------------

TEST(PerceptionCost, ZeroWithoutFeatures) {
  const FeatureCloud empty;
  auto vc = configured<VerticalCovisibilityCost>(&empty);
  auto para = configured<ParallaxCost>(&empty);
  Rng rng(48);
  const auto q = random_ctrl(rng, 20, 0.5, 0.5);
  ASSERT_TRUE(vc.prepare(q, 0.1));
  ASSERT_TRUE(para.prepare(q, 0.1));
  Eigen::Matrix3Xd g;
  EXPECT_EQ(eval_term(vc, q, 0.1, &g), 0.0);
  EXPECT_TRUE(g.isZero());
  EXPECT_EQ(eval_term(para, q, 0.1, &g), 0.0);
  EXPECT_TRUE(g.isZero());
}

TEST(VerticalCovisibilityCost, ZeroForLevelFlightWithFeaturesInTheVerticalBandPositiveWhenAbove) {
  // Level flight at 1.5 m along +x; features beside the path at flight height +- 0.3 m and
  // 2 .. 4 m to the side: elevation from every knot well inside +-28.5 deg.
  std::vector<Eigen::Vector3d> ring;
  for (int i = 0; i < 60; ++i) {
    const double x = -2.0 + 0.25 * i;
    ring.emplace_back(x, (i % 2 ? 1 : -1) * (2.0 + 0.03 * i), 1.5 + 0.3 * std::sin(i));
  }
  const auto q = straight_ctrl(40, 0.2, 0.0, 1.5);
  const double dt = 0.1;
  const FeatureCloud ring_cloud = cloud_of(ring);
  auto vc = configured<VerticalCovisibilityCost>(&ring_cloud);
  ASSERT_TRUE(vc.prepare(q, dt));
  ASSERT_GT(vc.feature_sets().total_features(), 500u);
  Eigen::Matrix3Xd g;
  EXPECT_EQ(eval_term(vc, q, dt, &g), 0.0);
  EXPECT_TRUE(g.isZero());

  // The same features lifted 4 m above the path: outside the band from every knot.
  std::vector<Eigen::Vector3d> above = ring;
  for (auto& f : above) f.z() += 4.0;
  const FeatureCloud above_cloud = cloud_of(above);
  auto vc_above = configured<VerticalCovisibilityCost>(&above_cloud);
  ASSERT_TRUE(vc_above.prepare(q, dt));
  ASSERT_GT(vc_above.feature_sets().total_features(), 100u);
  const double cost = eval_term(vc_above, q, dt, &g);
  EXPECT_GT(cost, 1.0);
  // Its gradient pulls the path up (descent direction raises z) towards the features.
  EXPECT_LT(g.row(2).sum(), 0.0);
}

TEST(VerticalCovisibilityCost, TiltingTowardsTheFeaturesLowersTheCost) {
  // A feature 40 deg above the horizon, 3 m ahead, is outside the 57 deg band at hover
  // (n1 = +z gives theta1 = 50 deg < 61.5 deg); accelerating away from it tilts n1 back.
  const Eigen::Vector3d f(3.0, 0.0, 1.5 + 3.0 * std::tan(40.0 * kPi / 180.0));
  const FeatureCloud cloud = cloud_of({f});
  auto vc = configured<VerticalCovisibilityCost>(&cloud);
  const double dt = 0.2;
  const auto hover = straight_ctrl(8, 0.0, 0.0, 1.5);
  ASSERT_TRUE(vc.prepare(hover, dt));
  const double c_hover = eval_term(vc, hover, dt, nullptr);
  EXPECT_GT(c_hover, 0.0);
  // Acceleration along -x tilts the thrust (and the camera's up axis) backwards: the
  // camera pitches up, towards the feature.
  Eigen::Matrix3Xd tilted = hover;
  for (int i = 0; i < 8; ++i) tilted(0, i) = -0.5 * 6.0 * (i * dt) * (i * dt);
  EXPECT_LT(eval_term(vc, tilted, dt, nullptr), c_hover);
}

TEST(ParallaxCost, GrowsWhenThePathPassesCloserToFeatures) {
  // One row of features along y = 0, z = 1.5; straight flights at the same speed (4 m/s,
  // dt = 0.1 s: 0.4 m per knot, rho_thr = 20 deg) at lateral offsets 1.0, 0.6 and 0.35 m.
  std::vector<Eigen::Vector3d> row;
  for (int i = 0; i < 40; ++i) row.emplace_back(0.25 * i, 0.0, 1.5);
  const FeatureCloud cloud = cloud_of(row);
  const double dt = 0.1;
  double previous = -1.0;
  for (const double offset : {1.5, 1.0, 0.6, 0.35}) {
    auto para = configured<ParallaxCost>(&cloud);
    const auto q = straight_ctrl(30, 0.4, offset, 1.5);
    ASSERT_TRUE(para.prepare(q, dt));
    const double c = eval_term(para, q, dt, nullptr);
    if (offset == 1.5) {
      EXPECT_EQ(c, 0.0) << "0.4 m per knot at 1.5 m stays under 20 deg";
    } else {
      EXPECT_GT(c, previous) << "offset " << offset;
    }
    previous = c;
  }
  EXPECT_GT(previous, 0.0);
}

TEST(ParallaxCost, ThresholdFollowsTheKnotSpan) {
  const FeatureCloud empty;
  auto para = configured<ParallaxCost>(&empty);
  EXPECT_NEAR(para.threshold_rad(0.1), 20.0 * (10.0 * kPi / 180.0) * 0.1, 1e-15);
}

}  // namespace
}  // namespace apace

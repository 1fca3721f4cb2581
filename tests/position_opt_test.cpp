// Stage-1 cost terms: values, analytic control-point gradients vs finite differences, the
// optimizer's free-variable objective, and no heap allocation while evaluating.
#include <gtest/gtest.h>

#include "apace/bspline/uniform_bspline.hpp"
#include "apace/core/rng.hpp"
#include "apace/position_opt/cost_terms.hpp"
#include "apace/position_opt/position_optimizer.hpp"
#include "support/alloc_counter.hpp"
#include "support/cost_term_eval.hpp"
#include "support/gradient_check.hpp"

namespace apace {
namespace {

using testing::max_gradient_error;
using testing::numeric_gradient;

Esdf make_box_world() {
  OccupancyGrid grid(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(8, 4, 3), 0.1);
  grid.add_box(Eigen::Vector3d(4, 2, 1), Eigen::Vector3d(1, 1, 2), 0.3);
  return Esdf(grid);
}

// A spline from (0.5, 2, 1.2) to (7.5, 2, 1.2) through the box region, with random jitter.
Eigen::Matrix3Xd random_ctrl(Rng& rng, int n, double jitter) {
  Eigen::Matrix3Xd q(3, n);
  for (int i = 0; i < n; ++i) {
    const double s = static_cast<double>(i) / (n - 1);
    q.col(i) = Eigen::Vector3d(0.5 + 7.0 * s, 2.0, 1.2) +
               jitter * Eigen::Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
  }
  return q;
}

using testing::eval_term;

void expect_gradient_matches(const PositionCostTerm& term, const Eigen::Matrix3Xd& q, double dt, double tol) {
  Eigen::Matrix3Xd g;
  const double f0 = eval_term(term, q, dt, &g);
  (void)f0;
  std::vector<double> x(q.data(), q.data() + q.size());
  const auto f = [&](const std::vector<double>& v) {
    Eigen::Matrix3Xd qq = Eigen::Map<const Eigen::Matrix3Xd>(v.data(), 3, q.cols());
    return eval_term(term, qq, dt, nullptr);
  };
  const auto num = numeric_gradient(f, x, 1e-6);
  std::vector<double> ana(g.data(), g.data() + g.size());
  double scale = 1e-6;
  for (double v : num) scale = std::max(scale, 1e-3 * std::abs(v));
  EXPECT_LT(max_gradient_error(ana, num, scale), tol) << term.name();
}

TEST(PositionCostTerms, SmoothnessGradientMatchesFiniteDifferences) {
  Rng rng(1);
  for (int trial = 0; trial < 5; ++trial) {
    const auto q = random_ctrl(rng, 12, 0.5);
    expect_gradient_matches(SmoothnessCost(), q, 0.2 + 0.1 * trial, 1e-5);
  }
}

TEST(PositionCostTerms, CollisionGradientMatchesFiniteDifferences) {
  const Esdf esdf = make_box_world();
  Rng rng(2);
  int active = 0;
  for (int trial = 0; trial < 8; ++trial) {
    const auto q = random_ctrl(rng, 14, 0.6);
    const CollisionCost term(&esdf, 0.8, 4);
    if (eval_term(term, q, 0.25, nullptr) > 0) ++active;
    expect_gradient_matches(term, q, 0.25, 2e-3);
  }
  EXPECT_GT(active, 4) << "the test paths must actually come near the box";
}

TEST(PositionCostTerms, CollisionZeroFarFromObstaclesAndPositiveInside) {
  const Esdf esdf = make_box_world();
  const CollisionCost term(&esdf, 0.5, 4);
  Eigen::Matrix3Xd far(3, 8), through(3, 8);
  for (int i = 0; i < 8; ++i) {
    far.col(i) = Eigen::Vector3d(1.0 + 0.1 * i, 2.0, 1.5);      // well away from box and walls
    through.col(i) = Eigen::Vector3d(3.3 + 0.2 * i, 2.0, 1.0);  // crosses the box
  }
  EXPECT_EQ(eval_term(term, far, 0.2, nullptr), 0.0);
  EXPECT_GT(eval_term(term, through, 0.2, nullptr), 0.01);
}

TEST(PositionCostTerms, FeasibilityGradientMatchesAndIsZeroWithinLimits) {
  Rng rng(3);
  const FeasibilityCost term(2.0, 2.5);
  for (int trial = 0; trial < 5; ++trial) {
    const auto q = random_ctrl(rng, 12, 0.4);
    EXPECT_GT(eval_term(term, q, 0.1, nullptr), 0.0) << "fast random spline must break limits";
    expect_gradient_matches(term, q, 0.1, 1e-4);
  }
  Eigen::Matrix3Xd slow(3, 10);
  for (int i = 0; i < 10; ++i) slow.col(i) = Eigen::Vector3d(0.1 * i, 0, 1);  // 0.5 m/s at dt 0.2
  EXPECT_EQ(eval_term(term, slow, 0.2, nullptr), 0.0);
}

TEST(PositionCostTerms, KnotSpanDerivativesMatchFiniteDifferences) {
  const Esdf esdf = make_box_world();
  const SmoothnessCost smooth;
  const CollisionCost collision(&esdf, 0.8, 4);
  const FeasibilityCost feasibility(2.0, 2.5);
  const TimeCost time;
  Rng rng(11);
  for (int trial = 0; trial < 5; ++trial) {
    const auto q = random_ctrl(rng, 14, 0.6);
    const double dt = 0.12 + 0.05 * trial;
    for (const PositionCostTerm* term : {static_cast<const PositionCostTerm*>(&smooth),
                                         static_cast<const PositionCostTerm*>(&collision),
                                         static_cast<const PositionCostTerm*>(&feasibility),
                                         static_cast<const PositionCostTerm*>(&time)}) {
      const auto d = testing::knot_span_derivative(*term, q, dt);
      EXPECT_LT(d.error(), 1e-5) << term->name() << " dt " << dt << ": " << d.analytic << " vs " << d.numeric;
    }
    EXPECT_LT(testing::knot_span_derivative(smooth, q, dt).analytic, 0.0) << "jerk falls as the flight slows";
    EXPECT_LT(testing::knot_span_derivative(feasibility, q, dt).numeric, 0.0) << "the random spline breaks the limits";
    EXPECT_GT(testing::knot_span_derivative(collision, q, dt).numeric, 0.0) << "the path must come near the box";
  }
  const auto d = testing::knot_span_derivative(time, random_ctrl(rng, 14, 0.0), 0.2);
  EXPECT_DOUBLE_EQ(d.analytic, 11.0) << "(N - 3) segments";
}

TEST(PositionCostTerms, PreparedCollisionCostKeepsItsTimeStep) {
  // With the span free, a faster pass by an obstacle must not lower the collision penalty.
  const Esdf esdf = make_box_world();
  Rng rng(12);
  const auto q = random_ctrl(rng, 14, 0.6);
  CollisionCost term(&esdf, 0.8, 4);
  const double free = testing::eval_term(term, q, 0.1, nullptr);
  ASSERT_GT(free, 0.0);
  EXPECT_NEAR(testing::eval_term(term, q, 0.2, nullptr), 2.0 * free, 1e-12 * free) << "unprepared: ~ dt";
  const ControlPointsView qv(q.data(), 3, q.cols());
  term.prepare(qv, 0.2);
  EXPECT_EQ(testing::eval_term(term, q, 0.1, nullptr), testing::eval_term(term, q, 0.2, nullptr));
  EXPECT_EQ(testing::knot_span_derivative(term, q, 0.1).analytic, 0.0);
  EXPECT_EQ(testing::knot_span_derivative(term, q, 0.1).numeric, 0.0);
}

// The objective's analytic gradient at x against central differences, and both at the end.
struct ObjectiveGradient {
  std::vector<double> analytic, numeric;
  double error = 0.0;  // max_gradient_error with a 1e-3 relative floor
};

ObjectiveGradient objective_gradient(PositionOptimizer& opt, const std::vector<double>& x) {
  ObjectiveGradient out;
  out.analytic.assign(x.size(), 0.0);
  opt.objective().evaluate(x, out.analytic);
  const auto f = [&](const std::vector<double>& v) { return opt.objective().evaluate(v, {}); };
  out.numeric = numeric_gradient(f, x, 1e-6);
  double scale = 1e-6;
  for (double v : out.numeric) scale = std::max(scale, 1e-3 * std::abs(v));
  out.error = max_gradient_error(out.analytic, out.numeric, scale);
  return out;
}

class OptimizerFixture : public ::testing::Test {
 protected:
  void SetUp() override {
    esdf_ = make_box_world();
    collision_.emplace(&esdf_, 0.6, 4);
    feasibility_.emplace(0.95 * 2.0, 0.95 * 2.5);
    ASSERT_TRUE(opt_.configure(64));
    ASSERT_TRUE(opt_.add_term(&smooth_, 1.0));
    ASSERT_TRUE(opt_.add_term(&*collision_, 100.0));
    ASSERT_TRUE(opt_.add_term(&*feasibility_, 10.0));
  }
  Esdf esdf_;
  SmoothnessCost smooth_;
  TimeCost time_;
  std::optional<CollisionCost> collision_;
  std::optional<FeasibilityCost> feasibility_;
  PositionOptimizer opt_;
};

TEST_F(OptimizerFixture, FreeObjectiveGradientMatchesFiniteDifferences) {
  Rng rng(4);
  const auto q = random_ctrl(rng, 20, 0.3);
  ASSERT_TRUE(opt_.bind(q, 0.3));
  const int nfree = opt_.num_free_variables();
  ASSERT_EQ(nfree, 3 * (20 - 6));
  const std::vector<double> x(q.data() + 9, q.data() + 9 + nfree);
  EXPECT_LT(objective_gradient(opt_, x).error, 2e-3);
}

TEST_F(OptimizerFixture, VariableKnotSpanGradientMatchesFiniteDifferences) {
  ASSERT_TRUE(opt_.add_term(&time_, 2.0));
  opt_.set_variable_knot_span(true);
  Rng rng(9);
  for (int trial = 0; trial < 3; ++trial) {
    const auto q = random_ctrl(rng, 20, 0.3);  // a start moving and accelerating
    ASSERT_TRUE(opt_.bind(q, 0.3));
    const int nfree = opt_.num_free_variables();
    ASSERT_EQ(nfree, 3 * (20 - 6) + 1);
    std::vector<double> x(q.data() + 9, q.data() + 9 + nfree - 1);
    x.push_back(0.3 * (trial - 1));  // the span variable
    const ObjectiveGradient g = objective_gradient(opt_, x);
    EXPECT_LT(g.error, 2e-3);
    EXPECT_NEAR(g.analytic.back(), g.numeric.back(), 1e-4 * std::max(1.0, std::abs(g.numeric.back()))) << "d / d u";
  }
}

TEST_F(OptimizerFixture, TimeTermSpeedsASlowFlightUpToTheLimitAndKeepsTheStartState) {
  // A straight, obstacle-free flight at about 0.6 m/s (limit 0.95 * 2 m/s), already moving
  // and accelerating at the start as a replan is.
  const int n = 24;
  Eigen::Matrix3Xd q(3, n);
  const double dt = 0.5;
  for (int i = 0; i < n; ++i) q.col(i) = Eigen::Vector3d(0.6 + 0.3 * std::min(i, n - 3), 3.3, 2.3);
  Eigen::Matrix3d head;
  const Eigen::Vector3d p0(0.6, 3.3, 2.3), v0(0.6, 0.05, 0.0), a0(0.2, 0.0, 0.1);
  start_control_points<3>(p0, v0, a0, dt, &head);
  q.leftCols<3>() = head;
  ASSERT_TRUE(opt_.add_term(&time_, 5.0));
  opt_.set_variable_knot_span(true);
  Eigen::Matrix3Xd fixed = q;
  const MinimizeResult r = opt_.optimize(fixed, dt, MinimizerBudget{400, 0.0, 1e-8, 1e-10, 0});
  EXPECT_LT(r.best_cost, r.initial_cost);
  const double fast_dt = opt_.optimized_dt();
  EXPECT_LT(fast_dt, 0.8 * dt) << "the time term must shorten the knot span; " << stop_reason_name(r.reason);
  const PositionSpline spline(fixed, fast_dt);
  EXPECT_TRUE(spline.position(0.0).isApprox(p0, 1e-9));
  EXPECT_TRUE(spline.velocity(0.0).isApprox(v0, 1e-9));
  EXPECT_TRUE(spline.acceleration(0.0).isApprox(a0, 1e-8));
  double vmax = 0.0;
  for (double t = 0.0; t <= spline.duration(); t += 0.01) vmax = std::max(vmax, spline.velocity(t).norm());
  EXPECT_GT(vmax, 0.8 * 0.95 * 2.0) << "near the limit where nothing else holds it back";
  EXPECT_LT(vmax, 1.05 * 2.0);

  opt_.set_variable_knot_span(false);
  Eigen::Matrix3Xd kept = q;
  opt_.optimize(kept, dt, MinimizerBudget{400, 0.0, 1e-8, 1e-10, 0});
  EXPECT_EQ(opt_.optimized_dt(), dt) << "a fixed span stays";
  // ... and so do the start control points, bit for bit (not rebuilt from the start state).
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) EXPECT_EQ(kept(r, c), q(r, c)) << "column " << c;
  }
  EXPECT_FALSE(kept.middleCols(3, n - 6).isApprox(q.middleCols(3, n - 6))) << "the free points moved";
}

TEST_F(OptimizerFixture, EvaluationAllocatesNothingAfterConfigure) {
  Rng rng(5);
  const auto q = random_ctrl(rng, 40, 0.3);
  ASSERT_TRUE(opt_.bind(q, 0.3));
  const int nfree = opt_.num_free_variables();
  std::vector<double> x(q.data() + 9, q.data() + 9 + nfree), g(static_cast<size_t>(nfree));
  const testing::AllocationCounter counter;
  double sum = 0.0;
  for (int i = 0; i < 50; ++i) sum += opt_.objective().evaluate(x, g);
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_GT(sum, 0.0);

  opt_.set_variable_knot_span(true);
  ASSERT_TRUE(opt_.bind(q, 0.3));
  x.push_back(0.1);
  g.push_back(0.0);
  const testing::AllocationCounter variable_span;
  for (int i = 0; i < 50; ++i) sum += opt_.objective().evaluate(x, g);
  EXPECT_EQ(variable_span.count(), 0u);
}

TEST_F(OptimizerFixture, OptimizationPushesPathOutOfTheBoxAndKeepsEndsFixed) {
  // A straight line through the box, at rest at both ends.
  const int n = 30;
  Eigen::Matrix3Xd q(3, n);
  for (int i = 0; i < n; ++i) {
    const double s = std::clamp((i - 2.0) / (n - 5.0), 0.0, 1.0);
    q.col(i) = Eigen::Vector3d(0.8 + 6.4 * s, 2.05, 1.0);
  }
  const double dt = 0.35;
  const Eigen::Matrix3Xd before = q;
  const double cost_before = opt_.total_cost(q, dt, nullptr);
  const MinimizeResult r = opt_.optimize(q, dt, MinimizerBudget{2000, 0.0, 1e-8, 1e-10, 0});
  EXPECT_LT(r.best_cost, cost_before);
  EXPECT_GT(r.evaluations, 0);
  EXPECT_TRUE(q.leftCols<3>().isApprox(before.leftCols<3>()));
  EXPECT_TRUE(q.rightCols<3>().isApprox(before.rightCols<3>()));
  const PositionSpline spline(q, dt);
  double min_d = 1e9;
  for (double t = 0; t <= spline.duration(); t += 0.01) min_d = std::min(min_d, esdf_.distance(spline.position(t)));
  EXPECT_GT(min_d, 0.3) << "optimized path must clear the box";
}

TEST_F(OptimizerFixture, BudgetBoundsEvaluations) {
  const int n = 30;
  Rng rng(6);
  auto q = random_ctrl(rng, n, 0.3);
  const MinimizeResult r = opt_.optimize(q, 0.3, MinimizerBudget{15, 0.0, 0.0, 0.0, 0});
  EXPECT_LE(r.evaluations, 16);
  EXPECT_EQ(r.reason, StopReason::kMaxIterations) << "nlopt code " << r.nlopt_code << " evals " << r.evaluations;
}

TEST_F(OptimizerFixture, RejectsTooManyControlPoints) {
  Eigen::Matrix3Xd q = Eigen::Matrix3Xd::Zero(3, 65);
  EXPECT_FALSE(opt_.bind(q, 0.2));
  const MinimizeResult r = opt_.optimize(q, 0.2, MinimizerBudget{});
  EXPECT_EQ(r.reason, StopReason::kFailed);
}

}  // namespace
}  // namespace apace

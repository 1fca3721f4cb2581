// Schur-complement marginalization (modules/vio marginalization.hpp): on a linear problem the
// kept states solve to the same values with the marginalized state and without it (its prior
// instead); the prior's ambient Jacobians match finite differences along Ceres's Plus with a
// quaternion block away from the linearization point, and its Minus agrees with that Plus;
// marginalizing at the optimum of a nonlinear (robust, quaternion) problem leaves that optimum
// where it was; unobserved directions are dropped, not inverted; malformed input is an error.
#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <random>

#include "apace/vio/marginalization.hpp"

namespace apace {
namespace {

// r = sum_k M_k x_k - c over 3-vectors: relative, absolute and loop factors of a chain.
class LinearCost final : public ceres::CostFunction {
 public:
  LinearCost(std::vector<Eigen::Matrix3d> M, Eigen::Vector3d c) : M_(std::move(M)), c_(std::move(c)) {
    set_num_residuals(3);
    for (std::size_t i = 0; i < M_.size(); ++i) mutable_parameter_block_sizes()->push_back(3);
  }
  bool Evaluate(double const* const* x, double* residuals, double** jacobians) const override {
    Eigen::Map<Eigen::Vector3d> r(residuals);
    r = -c_;
    for (std::size_t i = 0; i < M_.size(); ++i) {
      r += M_[i] * Eigen::Map<const Eigen::Vector3d>(x[i]);
      if (jacobians && jacobians[i]) {
        Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> J(jacobians[i]);
        J = M_[i];
      }
    }
    return true;
  }

 private:
  std::vector<Eigen::Matrix3d> M_;
  Eigen::Vector3d c_;
};

struct Factor {
  std::vector<int> states;
  std::shared_ptr<LinearCost> cost;
};

// A chain of five 3D points: an absolute factor on the first, relative factors along the
// chain, a loop from the last to the second and a weak absolute factor on the fourth, each
// with its own (non-isotropic) square-root information.
std::vector<Factor> chain_factors(std::mt19937* rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  const auto info = [&] {
    Eigen::Matrix3d L = Eigen::Matrix3d::Identity();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j <= i; ++j) L(i, j) += 0.3 * n(*rng);
    return L;
  };
  const auto vec = [&] { return Eigen::Vector3d(n(*rng), n(*rng), n(*rng)); };
  std::vector<Factor> f;
  const auto absolute = [&](int a, double w) {
    const Eigen::Matrix3d L = w * info();
    f.push_back({{a}, std::make_shared<LinearCost>(std::vector<Eigen::Matrix3d>{L}, L * vec())});
  };
  const auto relative = [&](int a, int b) {
    const Eigen::Matrix3d L = info();
    f.push_back({{a, b}, std::make_shared<LinearCost>(std::vector<Eigen::Matrix3d>{-L, L}, L * vec())});
  };
  absolute(0, 2.0);
  for (int i = 0; i < 4; ++i) relative(i, i + 1);
  relative(1, 4);
  absolute(3, 0.2);
  return f;
}

void solve_tightly(ceres::Problem* problem) {
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 100;
  options.function_tolerance = options.gradient_tolerance = options.parameter_tolerance = 1e-20;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, problem, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
}

ceres::Problem::Options borrowed() {
  ceres::Problem::Options o;
  o.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  o.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  return o;
}

class LinearChain : public ::testing::TestWithParam<std::vector<int>> {};

TEST_P(LinearChain, KeptStatesSolveTheSameWithThePrior) {
  const std::vector<int> marginalized = GetParam();
  const auto is_marginalized = [&](int s) { return std::count(marginalized.begin(), marginalized.end(), s) > 0; };
  std::mt19937 rng(11);
  const std::vector<Factor> factors = chain_factors(&rng);
  std::normal_distribution<double> n(0.0, 1.0);
  std::array<Eigen::Vector3d, 5> start;
  for (Eigen::Vector3d& x : start) x = Eigen::Vector3d(n(rng), n(rng), n(rng));

  std::array<Eigen::Vector3d, 5> full = start;
  ceres::Problem full_problem(borrowed());
  for (const Factor& f : factors) {
    std::vector<double*> blocks;
    for (int s : f.states) blocks.push_back(full[s].data());
    full_problem.AddResidualBlock(f.cost.get(), nullptr, blocks);
  }
  solve_tightly(&full_problem);

  // Marginalize at the start values (a linear problem's prior does not depend on them).
  std::array<Eigen::Vector3d, 5> reduced = start;
  std::vector<LinearBlock> blocks;
  for (int s = 0; s < 5; ++s) {
    blocks.push_back({reduced[s].data(), 3, nullptr, is_marginalized(s) ? BlockRole::kMarginalize : BlockRole::kKeep});
  }
  std::vector<LinearTerm> terms;
  ceres::Problem reduced_problem(borrowed());
  for (const Factor& f : factors) {
    std::vector<double*> b;
    for (int s : f.states) b.push_back(reduced[s].data());
    if (std::any_of(f.states.begin(), f.states.end(), is_marginalized)) {
      terms.push_back({f.cost.get(), nullptr, b});
    } else {
      reduced_problem.AddResidualBlock(f.cost.get(), nullptr, b);
    }
  }
  auto m = marginalize(terms, blocks);
  ASSERT_TRUE(m.has_value()) << m.error().message;
  EXPECT_EQ(m->dropped, 0);
  reduced_problem.AddResidualBlock(m->prior.get(), nullptr, m->blocks);
  solve_tightly(&reduced_problem);
  for (int s = 0; s < 5; ++s) {
    if (is_marginalized(s)) continue;
    EXPECT_LT((reduced[s] - full[s]).norm(), 1e-9) << "state " << s << ": " << reduced[s].transpose() << " vs "
                                                   << full[s].transpose();
  }
}

// The middle of the chain (two neighbours kept), two uncoupled states (two groups of H_mm), and
// the anchor (the prior carries the absolute information).
INSTANTIATE_TEST_SUITE_P(Marginalization, LinearChain,
                         ::testing::Values(std::vector<int>{2}, std::vector<int>{2, 4}, std::vector<int>{0}));

// r = R(q) p - z: a rotated point against a measured vector (nonlinear in q and p).
struct RotatedPoint {
  Eigen::Vector3d z;
  template <typename T>
  bool operator()(const T* q, const T* p, T* r) const {
    const Eigen::Map<const Eigen::Quaternion<T>> Q(q);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> P(p);
    Eigen::Map<Eigen::Matrix<T, 3, 1>> R(r);
    R = Q * P - z.cast<T>();
    return true;
  }
};

// r = |p - p'| - d
struct Range {
  double d;
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> A(a), B(b);
    r[0] = (A - B).norm() - T(d);
    return true;
  }
};

// r = p - a
struct Absolute {
  Eigen::Vector3d a;
  template <typename T>
  bool operator()(const T* p, T* r) const {
    Eigen::Map<Eigen::Matrix<T, 3, 1>> R(r);
    R = Eigen::Map<const Eigen::Matrix<T, 3, 1>>(p) - a.cast<T>();
    return true;
  }
};

// A rotation and three points: absolute factors on the points, each point rotated against a
// measurement (under a Huber loss), ranges p0-p1 and p1-p2; measurements off the truth so the
// optimum has non-zero residuals.
struct RotationProblem {
  Eigen::Quaterniond q;
  std::array<Eigen::Vector3d, 3> p;
  std::vector<std::unique_ptr<ceres::CostFunction>> costs;
  std::vector<std::vector<int>> blocks_of;  // 0: q, 1 + i: p_i
  ceres::HuberLoss huber{0.05};
  std::vector<bool> robust;

  explicit RotationProblem(std::uint32_t seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> n(0.0, 0.05);
    const Eigen::Quaterniond q_true(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, -1).normalized()));
    const std::array<Eigen::Vector3d, 3> p_true{Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 2, 0.5), Eigen::Vector3d(-1, 1, 2)};
    const auto noise = [&] { return Eigen::Vector3d(n(rng), n(rng), n(rng)); };
    for (int i = 0; i < 3; ++i) {
      costs.emplace_back(new ceres::AutoDiffCostFunction<Absolute, 3, 3>(new Absolute{p_true[i] + noise()}));
      blocks_of.push_back({1 + i});
      robust.push_back(false);
      costs.emplace_back(new ceres::AutoDiffCostFunction<RotatedPoint, 3, 4, 3>(new RotatedPoint{q_true * p_true[i] + noise()}));
      blocks_of.push_back({0, 1 + i});
      robust.push_back(true);
    }
    for (int i = 0; i < 2; ++i) {
      costs.emplace_back(new ceres::AutoDiffCostFunction<Range, 1, 3, 3>(new Range{(p_true[i] - p_true[i + 1]).norm() + n(rng)}));
      blocks_of.push_back({1 + i, 2 + i});
      robust.push_back(false);
    }
    q = q_true;
    p = p_true;
  }
  double* block(int b) { return b == 0 ? q.coeffs().data() : p[b - 1].data(); }
  std::vector<double*> blocks(std::size_t term) {
    std::vector<double*> out;
    for (int b : blocks_of[term]) out.push_back(block(b));
    return out;
  }
};

TEST(Marginalization, AtTheOptimumOfANonlinearProblemTheOptimumStays) {
  RotationProblem P(3);
  auto quaternion = std::make_shared<ceres::EigenQuaternionManifold>();
  ceres::Problem full(borrowed());
  full.AddParameterBlock(P.q.coeffs().data(), 4, quaternion.get());
  for (std::size_t t = 0; t < P.costs.size(); ++t) full.AddResidualBlock(P.costs[t].get(), P.robust[t] ? &P.huber : nullptr, P.blocks(t));
  solve_tightly(&full);
  const Eigen::Quaterniond q_opt = P.q;
  const std::array<Eigen::Vector3d, 3> p_opt = P.p;

  // Marginalize p1 (touched by q, p0, p2): the prior is on the quaternion and two points.
  std::vector<LinearBlock> blocks{{P.block(0), 4, quaternion, BlockRole::kKeep},
                                  {P.block(1), 3, nullptr, BlockRole::kKeep},
                                  {P.block(2), 3, nullptr, BlockRole::kMarginalize},
                                  {P.block(3), 3, nullptr, BlockRole::kKeep}};
  std::vector<LinearTerm> terms;
  ceres::Problem reduced(borrowed());
  reduced.AddParameterBlock(P.q.coeffs().data(), 4, quaternion.get());
  for (std::size_t t = 0; t < P.costs.size(); ++t) {
    const auto& b = P.blocks_of[t];
    if (std::count(b.begin(), b.end(), 2)) {
      terms.push_back({P.costs[t].get(), P.robust[t] ? &P.huber : nullptr, P.blocks(t)});
    } else {
      reduced.AddResidualBlock(P.costs[t].get(), P.robust[t] ? &P.huber : nullptr, P.blocks(t));
    }
  }
  auto m = marginalize(terms, blocks);
  ASSERT_TRUE(m.has_value()) << m.error().message;
  reduced.AddResidualBlock(m->prior.get(), nullptr, m->blocks);
  // Start away from the optimum; the reduced problem must come back to it.
  P.q = Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ())) * P.q;
  P.p[0] += Eigen::Vector3d(0.2, -0.1, 0.1);
  P.p[2] += Eigen::Vector3d(-0.1, 0.3, 0.0);
  solve_tightly(&reduced);
  EXPECT_LT(P.q.angularDistance(q_opt), 1e-8);
  EXPECT_LT((P.p[0] - p_opt[0]).norm(), 1e-8);
  EXPECT_LT((P.p[2] - p_opt[2]).norm(), 1e-8);
}

// The prior of the rotation problem marginalizing p1, linearized away from the optimum.
struct PriorFixture {
  RotationProblem P{5};
  std::shared_ptr<ceres::EigenQuaternionManifold> quaternion = std::make_shared<ceres::EigenQuaternionManifold>();
  Marginalization m;

  PriorFixture() {
    P.q = Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX())) * P.q;
    P.p[1] += Eigen::Vector3d(0.05, 0.02, -0.03);
    std::vector<LinearBlock> blocks{{P.block(0), 4, quaternion, BlockRole::kKeep},
                                    {P.block(1), 3, nullptr, BlockRole::kKeep},
                                    {P.block(2), 3, nullptr, BlockRole::kMarginalize},
                                    {P.block(3), 3, nullptr, BlockRole::kKeep}};
    std::vector<LinearTerm> terms;
    for (std::size_t t = 0; t < P.costs.size(); ++t) terms.push_back({P.costs[t].get(), P.robust[t] ? &P.huber : nullptr, P.blocks(t)});
    auto r = marginalize(terms, blocks);
    EXPECT_TRUE(r.has_value());
    if (r) m = std::move(*r);
  }
};

// The prior's Jacobians in each block's tangent space (ambient Jacobian times PlusJacobian,
// what Ceres uses) against central differences along Plus. Ceres's GradientChecker does the
// same, but its ProbeResults carry Eigen allocations across the (uninstrumented) library
// boundary, which the ASan build's Eigen frees differently.
double worst_tangent_jacobian_error(const MarginalPrior& prior, const std::vector<double*>& x,
                                    const std::vector<const ceres::Manifold*>& manifolds) {
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const int m = prior.num_residuals();
  const auto sizes = prior.parameter_block_sizes();
  std::vector<RowMajor> ambient;
  std::vector<double*> jacobians;
  for (int size : sizes) ambient.emplace_back(m, size);
  for (RowMajor& a : ambient) jacobians.push_back(a.data());
  Eigen::VectorXd r(m), r_plus(m), r_minus(m);
  EXPECT_TRUE(prior.Evaluate(x.data(), r.data(), jacobians.data()));
  double worst = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const int tangent = manifolds[i] ? manifolds[i]->TangentSize() : sizes[i];
    RowMajor plus_jacobian = RowMajor::Identity(sizes[i], tangent);
    if (manifolds[i]) manifolds[i]->PlusJacobian(x[i], plus_jacobian.data());
    const Eigen::MatrixXd analytic = ambient[i] * plus_jacobian;
    const Eigen::VectorXd x0 = Eigen::Map<const Eigen::VectorXd>(x[i], sizes[i]);
    for (int j = 0; j < tangent; ++j) {
      constexpr double kStep = 1e-6;
      Eigen::VectorXd delta = Eigen::VectorXd::Zero(tangent), moved(sizes[i]);
      for (double sign : {1.0, -1.0}) {
        delta[j] = sign * kStep;
        if (manifolds[i]) {
          manifolds[i]->Plus(x0.data(), delta.data(), moved.data());
        } else {
          moved = x0 + delta;
        }
        Eigen::Map<Eigen::VectorXd>(x[i], sizes[i]) = moved;
        EXPECT_TRUE(prior.Evaluate(x.data(), sign > 0 ? r_plus.data() : r_minus.data(), nullptr));
      }
      Eigen::Map<Eigen::VectorXd>(x[i], sizes[i]) = x0;
      const Eigen::VectorXd numeric = (r_plus - r_minus) / (2.0 * kStep);
      worst = std::max(worst, (analytic.col(j) - numeric).norm() / std::max(1.0, numeric.norm()));
    }
  }
  return worst;
}

TEST(Marginalization, ThePriorsJacobiansMatchFiniteDifferencesWithAQuaternion) {
  PriorFixture f;
  ASSERT_TRUE(f.m.prior);
  ASSERT_EQ(f.m.blocks.size(), 3u);  // q, p0, p2
  EXPECT_EQ(f.m.rank, 9);
  // Away from x0: a 0.3 rad rotation and 0.2 m in each point.
  Eigen::Quaterniond q = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(0, 1, 1).normalized())) * f.P.q;
  Eigen::Vector3d p0 = f.P.p[0] + Eigen::Vector3d(0.2, 0.1, -0.2), p2 = f.P.p[2] + Eigen::Vector3d(-0.2, 0.2, 0.1);
  const double error = worst_tangent_jacobian_error(*f.m.prior, {q.coeffs().data(), p0.data(), p2.data()},
                                                    {f.quaternion.get(), nullptr, nullptr});
  EXPECT_LT(error, 1e-7);
  // The approximation that ignores the rotation's curvature (tangent Jacobian times
  // MinusJacobian alone) is off by 15 % here: the check has teeth.
}

TEST(Marginalization, ThePriorsMinusAgreesWithCeresPlus) {
  PriorFixture f;
  ASSERT_TRUE(f.m.prior);
  const Eigen::Vector3d dq(0.05, -0.2, 0.1), dp0(0.3, 0.1, -0.1), dp2(-0.2, 0.0, 0.4);
  Eigen::Matrix<double, 9, 1> delta;
  delta << dq, dp0, dp2;
  Eigen::Quaterniond q;
  f.quaternion->Plus(f.P.q.coeffs().data(), dq.data(), q.coeffs().data());
  const Eigen::Vector3d p0 = f.P.p[0] + dp0, p2 = f.P.p[2] + dp2;
  const std::vector<const double*> x{q.coeffs().data(), p0.data(), p2.data()};
  Eigen::VectorXd r(f.m.prior->num_residuals());
  ASSERT_TRUE(f.m.prior->Evaluate(x.data(), r.data(), nullptr));
  EXPECT_LT((r - (f.m.prior->r0() + f.m.prior->J() * delta)).norm(), 1e-12);
  // A copy evaluates the same factor.
  const auto copy = f.m.prior->clone();
  Eigen::VectorXd r_copy(copy->num_residuals());
  ASSERT_TRUE(copy->Evaluate(x.data(), r_copy.data(), nullptr));
  EXPECT_EQ(r, r_copy);
}

TEST(Marginalization, UnobservedDirectionsAreDroppedNotInverted) {
  // m is seen only along x (by k) and z (absolutely): its y direction is unobserved.
  Eigen::Vector3d k(1, 2, 3), m(0.5, -1, 2);
  const Eigen::Matrix3d Px = Eigen::Vector3d(1, 0, 0).asDiagonal(), Pz = Eigen::Vector3d(0, 0, 1).asDiagonal();
  LinearCost rel({-Px, Px}, Eigen::Vector3d(0.1, 0, 0)), abs_m({Pz}, Eigen::Vector3d(0, 0, 1.0)),
      abs_k({Eigen::Matrix3d::Identity()}, Eigen::Vector3d(1, 1, 1));
  std::vector<LinearBlock> blocks{{k.data(), 3, nullptr, BlockRole::kKeep}, {m.data(), 3, nullptr, BlockRole::kMarginalize}};
  std::vector<LinearTerm> terms{{&rel, nullptr, {k.data(), m.data()}}, {&abs_m, nullptr, {m.data()}}, {&abs_k, nullptr, {k.data()}}};
  auto r = marginalize(terms, blocks);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_EQ(r->dropped, 1);  // m's y
  EXPECT_TRUE(r->prior->J().allFinite());
  EXPECT_TRUE(r->prior->r0().allFinite());
  // What remains on k is its absolute factor (the x link is uninformative once m is free).
  const Eigen::MatrixXd H = r->prior->J().transpose() * r->prior->J();
  EXPECT_LT((H - Eigen::Matrix3d::Identity()).norm(), 1e-9);
}

TEST(Marginalization, MalformedInputIsAnError) {
  Eigen::Vector3d a(1, 2, 3), b(0, 0, 0);
  LinearCost c({Eigen::Matrix3d::Identity()}, Eigen::Vector3d::Zero());
  // The term's block is not listed.
  auto r = marginalize({{&c, nullptr, {b.data()}}}, {{a.data(), 3, nullptr, BlockRole::kKeep}});
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  // A block listed twice.
  r = marginalize({{&c, nullptr, {a.data()}}}, {{a.data(), 3, nullptr, BlockRole::kKeep}, {a.data(), 3, nullptr, BlockRole::kKeep}});
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  // Nothing kept.
  r = marginalize({{&c, nullptr, {a.data()}}}, {{a.data(), 3, nullptr, BlockRole::kMarginalize}});
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kOptimizerFailed);
}

}  // namespace
}  // namespace apace

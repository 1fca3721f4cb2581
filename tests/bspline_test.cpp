// Tests of modules/bspline: evaluation against an independent Cox-de Boor basis and finite
// differences, knot points, weights, the jerk cost and its gradient, cost gradients built from
// basis_weights, start control points, the knot-point fit, clamping and allocation freedom.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <vector>

#include "apace/bspline/uniform_bspline.hpp"
#include "apace/core/rng.hpp"
#include "support/alloc_counter.hpp"
#include "support/alloc_guard.hpp"


namespace apace {
namespace {

double dt_pow(double dt, int r) {
  double p = 1.0;
  for (int i = 0; i < r; ++i) p *= dt;
  return p;
}

template <int D>
UniformBSpline<D> random_spline(Rng& rng, int n, double dt, double amplitude = 2.0) {
  typename UniformBSpline<D>::ControlPoints q(D, n);
  for (int j = 0; j < n; ++j)
    for (int c = 0; c < D; ++c) q(c, j) = rng.uniform(-amplitude, amplitude);
  return UniformBSpline<D>(q, dt);
}

template <int D>
Eigen::Matrix<double, D, 1> random_point(Rng& rng, double amplitude) {
  Eigen::Matrix<double, D, 1> p;
  for (int c = 0; c < D; ++c) p[c] = rng.uniform(-amplitude, amplitude);
  return p;
}

// Cox-de Boor recursion on the uniform knot vector t_j = (j - 3) dt: an evaluation that shares
// nothing with the matrix form under test.
double cox_de_boor(int i, int p, double t, double dt) {
  auto tk = [dt](int j) { return (j - 3) * dt; };
  if (p == 0) return (tk(i) <= t && t < tk(i + 1)) ? 1.0 : 0.0;
  const double left = (t - tk(i)) / (tk(i + p) - tk(i)) * cox_de_boor(i, p - 1, t, dt);
  const double right =
      (tk(i + p + 1) - t) / (tk(i + p + 1) - tk(i + 1)) * cox_de_boor(i + 1, p - 1, t, dt);
  return left + right;
}

// ---------------------------------------------------------------------------------------------
TEST(LocateSegment, SegmentsKnotsAndClamping) {
  const double dt = 0.25;
  const int ns = 4;  // duration 1.0
  SplineSegment s = locate_segment(0.0, dt, ns);
  EXPECT_EQ(s.k, 0);
  EXPECT_DOUBLE_EQ(s.u, 0.0);
  s = locate_segment(0.3, dt, ns);
  EXPECT_EQ(s.k, 1);
  EXPECT_NEAR(s.u, 0.2, 1e-12);
  for (int k = 0; k < ns; ++k) {  // k * dt starts segment k even with rounding in k * dt / dt
    s = locate_segment(k * dt, dt, ns);
    EXPECT_EQ(s.k, k);
    EXPECT_DOUBLE_EQ(s.u, 0.0);
  }
  for (int k = 0; k < 50; ++k) {  // dt not representable: 0.1
    s = locate_segment(k * 0.1, 0.1, 50);
    EXPECT_EQ(s.k, k);
    EXPECT_NEAR(s.u, 0.0, 1e-9);
  }
  s = locate_segment(1.0, dt, ns);  // t == duration: last segment, u = 1
  EXPECT_EQ(s.k, ns - 1);
  EXPECT_DOUBLE_EQ(s.u, 1.0);
  s = locate_segment(7.0, dt, ns);
  EXPECT_EQ(s.k, ns - 1);
  EXPECT_DOUBLE_EQ(s.u, 1.0);
  s = locate_segment(-3.0, dt, ns);
  EXPECT_EQ(s.k, 0);
  EXPECT_DOUBLE_EQ(s.u, 0.0);
  s = locate_segment(std::nan(""), dt, ns);
  EXPECT_EQ(s.k, 0);
  EXPECT_DOUBLE_EQ(s.u, 0.0);
  s = locate_segment(0.5, dt, 0);
  EXPECT_EQ(s.k, 0);
  EXPECT_DOUBLE_EQ(s.u, 0.0);
}

TEST(BasisWeights, PartitionOfUnityAndOutOfRangeOrders) {
  for (int i = 0; i <= 20; ++i) {
    const double u = i / 20.0;
    const Eigen::Vector4d w0 = basis_weights(u, 0);
    EXPECT_NEAR(w0.sum(), 1.0, 1e-14) << "u=" << u;
    EXPECT_GE(w0.minCoeff(), 0.0) << "u=" << u;
    for (int r = 1; r <= 3; ++r) EXPECT_NEAR(basis_weights(u, r).sum(), 0.0, 1e-13) << r;
    EXPECT_EQ(basis_weights(u, 4), Eigen::Vector4d::Zero());
    EXPECT_EQ(basis_weights(u, -1), Eigen::Vector4d::Zero());
  }
  for (double dt : {0.1, 0.7, 3.0}) {
    EXPECT_NEAR(knot_weights(0, dt).sum(), 1.0, 1e-15);
    EXPECT_NEAR(knot_weights(1, dt).sum(), 0.0, 1e-12);
    EXPECT_NEAR(knot_weights(2, dt).sum(), 0.0, 1e-12);
    EXPECT_EQ(knot_weights(3, dt), Eigen::Vector3d::Zero());
  }
}

TEST(BasisWeights, ContinuousAcrossSegmentsAndEqualKnotWeights) {
  // The weights at u = 1 on Q_k..Q_{k+3} equal those at u = 0 on Q_{k+1}..Q_{k+4} for the C^2
  // orders, and the u = 0 weights are the knot weights.
  for (int r = 0; r <= 2; ++r) {
    const Eigen::Vector4d end = basis_weights(1.0, r);
    const Eigen::Vector4d start = basis_weights(0.0, r);
    EXPECT_NEAR(end[0], 0.0, 1e-14);
    EXPECT_NEAR(start[3], 0.0, 1e-14);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(end[i + 1], start[i], 1e-14) << r;
    for (double dt : {0.1, 0.7, 3.0}) {
      const Eigen::Vector3d kw = knot_weights(r, dt);
      for (int i = 0; i < 3; ++i) EXPECT_NEAR(kw[i], start[i] / dt_pow(dt, r), 1e-12) << r;
    }
  }
  EXPECT_EQ(basis_weights(0.3, 3), Eigen::Vector4d(-1.0, 3.0, -3.0, 1.0));
}

TEST(UniformBSpline, SizesAndEmpty) {
  UniformBSpline<3> none;
  EXPECT_TRUE(none.empty());
  EXPECT_EQ(none.position(0.5), Eigen::Vector3d::Zero());
  EXPECT_EQ(none.knot(0, 1), Eigen::Vector3d::Zero());
  Rng rng(1);
  const auto s = random_spline<3>(rng, 9, 0.2);
  EXPECT_FALSE(s.empty());
  EXPECT_EQ(s.num_control_points(), 9);
  EXPECT_EQ(s.num_segments(), 6);
  EXPECT_EQ(s.num_knot_points(), 7);
  EXPECT_DOUBLE_EQ(s.duration(), 6 * 0.2);
  EXPECT_EQ(s.evaluate(0.3, 4), Eigen::Vector3d::Zero());
}

TEST(UniformBSpline, PositionMatchesCoxDeBoor) {
  Rng rng(11);
  for (double dt : {0.05, 0.3, 1.7}) {
    const auto s = random_spline<3>(rng, 12, dt);
    for (int m = 0; m < 60; ++m) {
      const double t = rng.uniform(0.0, s.duration());
      Eigen::Vector3d expected = Eigen::Vector3d::Zero();
      for (int i = 0; i < s.num_control_points(); ++i)
        expected += cox_de_boor(i, kSplineDegree, t, dt) * s.control_points().col(i);
      const Eigen::Vector3d got = s.position(t);
      EXPECT_LT((got - expected).norm(), 1e-12) << "dt=" << dt << " t=" << t;
    }
  }
}

template <int D>
void check_derivatives_by_finite_differences(std::uint64_t seed) {
  Rng rng(seed);
  for (double dt : {0.05, 0.2, 1.0, 2.5}) {
    const double amp = 2.0;
    const auto s = random_spline<D>(rng, 10, dt, amp);
    for (int k = 0; k < s.num_segments(); ++k) {
      for (int m = 0; m < 4; ++m) {
        const double t = (k + rng.uniform(0.1, 0.9)) * dt;
        const double h = 1e-4 * dt;
        for (int r = 1; r <= 3; ++r) {
          const auto fd = ((s.evaluate(t + h, r - 1) - s.evaluate(t - h, r - 1)) / (2.0 * h)).eval();
          const auto an = s.evaluate(t, r);
          const double scale = 8.0 * amp / dt_pow(dt, r);  // bound on |C^(r)|
          EXPECT_LT((fd - an).norm(), 1e-6 * scale)
              << "D=" << D << " dt=" << dt << " t=" << t << " order=" << r;
        }
      }
    }
    // The named accessors are evaluate() of their order.
    const double t = 0.37 * s.duration();
    EXPECT_EQ(s.position(t), s.evaluate(t, 0));
    EXPECT_EQ(s.velocity(t), s.evaluate(t, 1));
    EXPECT_EQ(s.acceleration(t), s.evaluate(t, 2));
    EXPECT_EQ(s.jerk(t), s.evaluate(t, 3));
  }
}

TEST(UniformBSpline, DerivativesMatchFiniteDifferences1D) { check_derivatives_by_finite_differences<1>(21); }
TEST(UniformBSpline, DerivativesMatchFiniteDifferences2D) { check_derivatives_by_finite_differences<2>(22); }
TEST(UniformBSpline, DerivativesMatchFiniteDifferences3D) { check_derivatives_by_finite_differences<3>(23); }

TEST(UniformBSpline, KnotEqualsEvaluateAtKnotTime) {
  Rng rng(31);
  for (double dt : {0.1, 0.45, 2.0}) {
    const auto s = random_spline<3>(rng, 11, dt);
    const auto& q = s.control_points();
    for (int k = 0; k <= s.num_segments(); ++k) {
      for (int r = 0; r <= 3; ++r) {
        const double scale = 8.0 * 2.0 / dt_pow(dt, r);
        EXPECT_LT((s.knot(k, r) - s.evaluate(k * dt, r)).norm(), 1e-11 * scale)
            << "k=" << k << " r=" << r << " dt=" << dt;
      }
      // Independent formulas of the paper for the knot point and its derivatives.
      const Eigen::Vector3d p = (q.col(k) + 4.0 * q.col(k + 1) + q.col(k + 2)) / 6.0;
      const Eigen::Vector3d v = (q.col(k + 2) - q.col(k)) / (2.0 * dt);
      const Eigen::Vector3d a = (q.col(k) - 2.0 * q.col(k + 1) + q.col(k + 2)) / (dt * dt);
      EXPECT_LT((s.knot(k, 0) - p).norm(), 1e-13);
      EXPECT_LT((s.knot(k, 1) - v).norm(), 1e-12 / dt);
      EXPECT_LT((s.knot(k, 2) - a).norm(), 1e-12 / (dt * dt));
    }
    // Jerk at a knot is that of the segment starting there (the last segment at the end).
    const int ns = s.num_segments();
    EXPECT_LT((s.knot(2, 3) - s.evaluate(2.5 * dt, 3)).norm(), 1e-9 / dt_pow(dt, 3));
    EXPECT_LT((s.knot(ns, 3) - s.evaluate((ns - 0.5) * dt, 3)).norm(), 1e-9 / dt_pow(dt, 3));
    // Out-of-range knot indices are clamped.
    EXPECT_EQ(s.knot(-2, 0), s.knot(0, 0));
    EXPECT_EQ(s.knot(ns + 5, 1), s.knot(ns, 1));
  }
}

TEST(UniformBSpline, EvaluationClampsOutsideDomain) {
  Rng rng(41);
  const auto s = random_spline<3>(rng, 8, 0.3);
  const double end = s.duration();
  const auto& q = s.control_points();
  for (int r = 0; r <= 3; ++r) {
    EXPECT_EQ(s.evaluate(-1.0, r), s.evaluate(0.0, r)) << r;
    EXPECT_EQ(s.evaluate(-1e-9, r), s.evaluate(0.0, r)) << r;
    EXPECT_EQ(s.evaluate(end + 5.0, r), s.evaluate(end, r)) << r;
    EXPECT_EQ(s.evaluate(end + 1e-9, r), s.evaluate(end, r)) << r;
    EXPECT_EQ(s.evaluate(std::nan(""), r), s.evaluate(0.0, r)) << r;
  }
  const int n = s.num_control_points();
  const Eigen::Vector3d last = (q.col(n - 3) + 4.0 * q.col(n - 2) + q.col(n - 1)) / 6.0;
  EXPECT_LT((s.position(end) - last).norm(), 1e-13);
  EXPECT_LT((s.position(end + 3.0) - last).norm(), 1e-13);
  const Eigen::Vector3d first = (q.col(0) + 4.0 * q.col(1) + q.col(2)) / 6.0;
  EXPECT_LT((s.position(-3.0) - first).norm(), 1e-13);
}

// ---------------------------------------------------------------------------------------------
// Composite Simpson of |jerk|^2 on every segment; the ends are moved 1e-9 dt inside so that
// each segment uses its own (constant) jerk rather than the neighbour's.
template <int D>
double simpson_jerk_integral(const UniformBSpline<D>& s) {
  const double dt = s.dt();
  double total = 0.0;
  for (int k = 0; k < s.num_segments(); ++k) {
    const double a = k * dt + 1e-9 * dt;
    const double b = (k + 1) * dt - 1e-9 * dt;
    const int m = 6;
    const double h = (b - a) / m;
    double sum = 0.0;
    for (int i = 0; i <= m; ++i) {
      const double f = s.jerk(a + i * h).squaredNorm();
      sum += f * ((i == 0 || i == m) ? 1.0 : (i % 2 == 1 ? 4.0 : 2.0));
    }
    total += sum * h / 3.0;
  }
  return total;
}

template <int D>
void check_jerk_cost(std::uint64_t seed) {
  Rng rng(seed);
  for (double dt : {0.1, 0.35, 2.0}) {
    const auto s = random_spline<D>(rng, 9, dt);
    const auto& cp = s.control_points();
    const std::vector<double> q(cp.data(), cp.data() + cp.size());
    const double cost = jerk_cost(q, D, dt, nullptr);
    const double integral = simpson_jerk_integral(s);
    EXPECT_GT(cost, 0.0);
    EXPECT_NEAR(cost, integral, 1e-7 * integral) << "D=" << D << " dt=" << dt;

    // Gradient: added into a prefilled buffer, equal to central differences.
    std::vector<double> grad(q.size());
    for (auto& g : grad) g = rng.uniform(-1.0, 1.0);
    const std::vector<double> prefill = grad;
    const double cost2 = jerk_cost(q, D, dt, grad.data());
    EXPECT_EQ(cost2, cost);
    double gmax = 0.0;
    for (std::size_t i = 0; i < q.size(); ++i) gmax = std::max(gmax, std::abs(grad[i] - prefill[i]));
    for (std::size_t i = 0; i < q.size(); ++i) {
      std::vector<double> qp = q, qm = q;
      const double h = 1e-5;
      qp[i] += h;
      qm[i] -= h;
      const double fd = (jerk_cost(qp, D, dt, nullptr) - jerk_cost(qm, D, dt, nullptr)) / (2.0 * h);
      EXPECT_NEAR(grad[i] - prefill[i], fd, 1e-6 * std::max(1.0, gmax)) << "i=" << i << " dt=" << dt;
    }
  }
}

TEST(JerkCost, MatchesSimpsonIntegralAndFiniteDifferenceGradient1D) { check_jerk_cost<1>(51); }
TEST(JerkCost, MatchesSimpsonIntegralAndFiniteDifferenceGradient3D) { check_jerk_cost<3>(53); }

TEST(JerkCost, ZeroForCubicsThroughLinesAndForTooFewPoints) {
  // Control points on a line (a linear spline) have no jerk.
  std::vector<double> line;
  for (int j = 0; j < 8; ++j) {
    line.push_back(1.0 + 0.5 * j);
    line.push_back(-2.0 * j);
  }
  std::vector<double> grad(line.size(), 0.0);
  EXPECT_NEAR(jerk_cost(line, 2, 0.1, grad.data()), 0.0, 1e-6);
  for (double g : grad) EXPECT_NEAR(g, 0.0, 1e-3);
  // Fewer than 4 control points, bad dim or dt: cost 0 and grad untouched.
  std::vector<double> three = {1.0, 5.0, -2.0};
  std::vector<double> g3 = {7.0, 7.0, 7.0};
  EXPECT_EQ(jerk_cost(three, 1, 0.1, g3.data()), 0.0);
  EXPECT_EQ(g3, std::vector<double>(3, 7.0));
  EXPECT_EQ(jerk_cost(line, 0, 0.1, nullptr), 0.0);
  EXPECT_EQ(jerk_cost(line, 2, 0.0, nullptr), 0.0);
}

// ---------------------------------------------------------------------------------------------
// A generic cost sum_m |C^(r_m)(t_m) - c_m|^2, its gradient from basis_weights as the header
// describes, and central differences of the same cost.
TEST(CostGradient, FromBasisWeightsMatchesFiniteDifferences) {
  Rng rng(61);
  for (double dt : {0.1, 0.8}) {
    auto s = random_spline<3>(rng, 10, dt);
    struct Term {
      double t;
      int order;
      Eigen::Vector3d target;
    };
    std::vector<Term> terms;
    const double times[] = {0.0, 0.37 * s.duration(), 2.0 * dt, 0.81 * s.duration(), s.duration()};
    for (double t : times)
      for (int r = 0; r <= 2; ++r) terms.push_back({t, r, random_point<3>(rng, 3.0)});

    auto cost = [&](const UniformBSpline<3>& sp) {
      double c = 0.0;
      for (const auto& term : terms) c += (sp.evaluate(term.t, term.order) - term.target).squaredNorm();
      return c;
    };
    Eigen::Matrix3Xd grad = Eigen::Matrix3Xd::Zero(3, s.num_control_points());
    for (const auto& term : terms) {
      const SplineSegment seg = locate_segment(term.t, dt, s.num_segments());
      const Eigen::Vector4d w = basis_weights(seg.u, term.order) / dt_pow(dt, term.order);
      const Eigen::Vector3d dg = 2.0 * (s.evaluate(term.t, term.order) - term.target);
      for (int i = 0; i < 4; ++i) grad.col(seg.k + i) += w[i] * dg;
    }
    const double gmax = grad.cwiseAbs().maxCoeff();
    for (int j = 0; j < s.num_control_points(); ++j) {
      for (int c = 0; c < 3; ++c) {
        const double h = 1e-6;
        UniformBSpline<3> sp = s, sm = s;
        sp.control_points()(c, j) += h;
        sm.control_points()(c, j) -= h;
        const double fd = (cost(sp) - cost(sm)) / (2.0 * h);
        EXPECT_NEAR(grad(c, j), fd, 1e-6 * std::max(1.0, gmax)) << "j=" << j << " c=" << c;
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
template <int D>
void check_start_control_points(std::uint64_t seed) {
  Rng rng(seed);
  for (double dt : {0.05, 0.3, 1.5}) {
    using V = Eigen::Matrix<double, D, 1>;
    const V p0 = random_point<D>(rng, 5.0), v0 = random_point<D>(rng, 3.0), a0 = random_point<D>(rng, 4.0);
    Eigen::Matrix<double, D, 3> head;
    start_control_points<D>(p0, v0, a0, dt, &head);
    typename UniformBSpline<D>::ControlPoints q(D, 7);
    q.leftCols(3) = head;
    for (int j = 3; j < 7; ++j) q.col(j) = random_point<D>(rng, 5.0);
    const UniformBSpline<D> s(q, dt);
    EXPECT_LT((s.position(0.0) - p0).norm(), 1e-12) << dt;
    EXPECT_LT((s.velocity(0.0) - v0).norm(), 1e-12 * (1.0 + 5.0 / dt)) << dt;
    EXPECT_LT((s.acceleration(0.0) - a0).norm(), 1e-12 * (1.0 + 5.0 / (dt * dt))) << dt;
  }
  start_control_points<D>(Eigen::Matrix<double, D, 1>::Zero(), Eigen::Matrix<double, D, 1>::Zero(),
                          Eigen::Matrix<double, D, 1>::Zero(), 0.1, nullptr);  // tolerated
}

TEST(StartControlPoints, SplineStartsAtGivenState) {
  check_start_control_points<1>(71);
  check_start_control_points<2>(72);
  check_start_control_points<3>(73);
}

// ---------------------------------------------------------------------------------------------
TEST(FitKnotPoints, HelixKnotPointsAndBoundaryDerivatives) {
  const double radius = 2.0, omega = 1.0, climb = 0.5;
  auto pos = [&](double t) {
    return Eigen::Vector3d(radius * std::cos(omega * t), radius * std::sin(omega * t), climb * t);
  };
  auto vel = [&](double t) {
    return Eigen::Vector3d(-radius * omega * std::sin(omega * t), radius * omega * std::cos(omega * t), climb);
  };
  auto acc = [&](double t) {
    const double w2 = omega * omega;
    return Eigen::Vector3d(-radius * w2 * std::cos(omega * t), -radius * w2 * std::sin(omega * t), 0.0);
  };
  for (double dt : {0.05, 0.1, 0.2}) {
    const int k_pts = static_cast<int>(std::lround(6.0 / dt)) + 1;
    std::vector<Eigen::Vector3d> points;
    for (int i = 0; i < k_pts; ++i) points.push_back(pos(i * dt));
    const double t_end = (k_pts - 1) * dt;
    const auto q = fit_knot_points<3>(points, dt, vel(0.0), acc(0.0), vel(t_end), acc(t_end));
    ASSERT_EQ(q.cols(), k_pts + 2);
    const UniformBSpline<3> s(q, dt);
    ASSERT_EQ(s.num_knot_points(), k_pts);
    double worst = 0.0;
    for (int i = 0; i < k_pts; ++i) worst = std::max(worst, (s.knot(i, 0) - points[i]).norm());
    EXPECT_LT(worst, 0.02 * radius * dt * dt * dt * dt) << "dt=" << dt;  // error is O(dt^4)
    EXPECT_LT((s.velocity(0.0) - vel(0.0)).norm(), 1e-9);
    EXPECT_LT((s.acceleration(0.0) - acc(0.0)).norm(), 1e-9);
    EXPECT_LT((s.velocity(t_end) - vel(t_end)).norm(), 1e-9);
    EXPECT_LT((s.acceleration(t_end) - acc(t_end)).norm(), 1e-9);
    // In between, the spline follows the helix too.
    for (int m = 0; m < 50; ++m) {
      const double t = t_end * m / 49.0;
      EXPECT_LT((s.position(t) - pos(t)).norm(), 0.025 * radius * dt * dt * dt * dt) << "t=" << t << " dt=" << dt;
    }
  }
}

TEST(FitKnotPoints, OneDimensionalRampIsExact) {
  const double dt = 0.1, rate = 0.3;
  std::vector<Eigen::Matrix<double, 1, 1>> yaw;
  for (int i = 0; i < 15; ++i) yaw.push_back(Eigen::Matrix<double, 1, 1>(0.2 + rate * i * dt));
  const Eigen::Matrix<double, 1, 1> v(rate), a(0.0);
  const auto q = fit_knot_points<1>(yaw, dt, v, a, v, a);
  const YawSpline s(q, dt);
  for (int i = 0; i < 15; ++i) EXPECT_NEAR(s.knot(i, 0)[0], yaw[i][0], 1e-12);
  for (int m = 0; m <= 20; ++m) {
    const double t = s.duration() * m / 20.0;
    EXPECT_NEAR(s.velocity(t)[0], rate, 1e-10);
    EXPECT_NEAR(s.acceleration(t)[0], 0.0, 1e-8);
  }
}

// Knot points and boundary derivatives of a random spline are consistent data: the fit must
// return that very spline, for every size including the degenerate K = 2 and 3.
template <int D>
void check_fit_recovers_spline(std::uint64_t seed) {
  Rng rng(seed);
  for (int k_pts = 2; k_pts <= 40; ++k_pts) {
    const double dt = rng.uniform(0.05, 1.0);
    const auto s = random_spline<D>(rng, k_pts + 2, dt);
    std::vector<Eigen::Matrix<double, D, 1>> points;
    for (int i = 0; i < k_pts; ++i) points.push_back(s.knot(i, 0));
    const int last = s.num_segments();
    const auto q = fit_knot_points<D>(points, dt, s.knot(0, 1), s.knot(0, 2), s.knot(last, 1), s.knot(last, 2));
    ASSERT_EQ(q.cols(), k_pts + 2);
    EXPECT_LT((q - s.control_points()).cwiseAbs().maxCoeff(), 1e-9) << "K=" << k_pts << " D=" << D;
  }
}

TEST(FitKnotPoints, RecoversSplineFromItsOwnKnotPoints) {
  check_fit_recovers_spline<1>(81);
  check_fit_recovers_spline<2>(82);
  check_fit_recovers_spline<3>(83);
}

// For arbitrary (inconsistent) data, K >= 3: the boundary rows hold to rounding and the knot
// residual is least-squares optimal among all control points meeting them, i.e. A^T r is
// orthogonal to the null space of the boundary rows.
TEST(FitKnotPoints, IsLeastSquaresOptimalUnderExactBoundaryRows) {
  Rng rng(91);
  for (int k_pts = 3; k_pts <= 30; ++k_pts) {
    const double dt = rng.uniform(0.05, 1.0);
    std::vector<Eigen::Vector3d> points;
    for (int i = 0; i < k_pts; ++i) points.push_back(random_point<3>(rng, 4.0));
    const Eigen::Vector3d v0 = random_point<3>(rng, 2.0), a0 = random_point<3>(rng, 2.0);
    const Eigen::Vector3d v1 = random_point<3>(rng, 2.0), a1 = random_point<3>(rng, 2.0);
    const auto q = fit_knot_points<3>(points, dt, v0, a0, v1, a1);
    ASSERT_EQ(q.cols(), k_pts + 2);
    const UniformBSpline<3> s(q, dt);
    const int last = s.num_segments();
    const double qmax = q.cwiseAbs().maxCoeff();
    EXPECT_LT((s.knot(0, 1) - v0).norm(), 1e-12 * (1.0 + qmax / dt)) << k_pts;
    EXPECT_LT((s.knot(0, 2) - a0).norm(), 1e-12 * (1.0 + qmax / (dt * dt))) << k_pts;
    EXPECT_LT((s.knot(last, 1) - v1).norm(), 1e-12 * (1.0 + qmax / dt)) << k_pts;
    EXPECT_LT((s.knot(last, 2) - a1).norm(), 1e-12 * (1.0 + qmax / (dt * dt))) << k_pts;

    const int n = k_pts + 2;
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(k_pts, n);
    Eigen::MatrixXd b(k_pts, 3);
    for (int i = 0; i < k_pts; ++i) {
      a(i, i) = 1.0 / 6.0;
      a(i, i + 1) = 4.0 / 6.0;
      a(i, i + 2) = 1.0 / 6.0;
      b.row(i) = points[i].transpose();
    }
    Eigen::MatrixXd c = Eigen::MatrixXd::Zero(4, n);
    c.row(0).head(3) << -1.0, 0.0, 1.0;
    c.row(1).head(3) << 1.0, -2.0, 1.0;
    c.row(2).tail(3) << -1.0, 0.0, 1.0;
    c.row(3).tail(3) << 1.0, -2.0, 1.0;
    const Eigen::MatrixXd z = c.fullPivLu().kernel();
    ASSERT_EQ(z.cols(), n - 4);
    const Eigen::MatrixXd residual = a * q.transpose() - b;
    EXPECT_GT(residual.norm(), 1e-6);  // the data really is inconsistent
    const Eigen::MatrixXd projected = z.transpose() * (a.transpose() * residual);
    EXPECT_LT(projected.cwiseAbs().maxCoeff(), 1e-10 * (1.0 + b.norm())) << "K=" << k_pts;
  }
}

TEST(FitKnotPoints, TwoPointsGiveOneFiniteSegmentAndBadInputGivesNothing) {
  std::vector<Eigen::Vector2d> two = {Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(1.0, 0.5)};
  const Eigen::Vector2d z = Eigen::Vector2d::Zero();
  const auto q = fit_knot_points<2>(two, 0.5, Eigen::Vector2d(1.0, 0.0), z, Eigen::Vector2d(3.0, 1.0), z);
  ASSERT_EQ(q.cols(), 4);
  EXPECT_TRUE(q.allFinite());
  std::vector<Eigen::Vector2d> one = {Eigen::Vector2d(0.0, 0.0)};
  EXPECT_EQ(fit_knot_points<2>(one, 0.5, z, z, z, z).cols(), 0);
  EXPECT_EQ(fit_knot_points<2>(two, 0.0, z, z, z, z).cols(), 0);
  EXPECT_EQ(fit_knot_points<2>(two, -1.0, z, z, z, z).cols(), 0);
  EXPECT_EQ(fit_knot_points<2>(two, std::nan(""), z, z, z, z).cols(), 0);
}

// ---------------------------------------------------------------------------------------------
TEST(NoAllocation, NoexceptFunctionsNeverTouchTheHeap) {
  Rng rng(101);
  const auto s3 = random_spline<3>(rng, 30, 0.1);
  const auto s1 = random_spline<1>(rng, 30, 0.1);
  const auto& cp = s3.control_points();
  const std::vector<double> q(cp.data(), cp.data() + cp.size());
  std::vector<double> grad(q.size(), 0.0);
  Eigen::Matrix<double, 3, 3> head;
  double sink = 0.0;

  // Sanity check of the counter itself (it sees Eigen's malloc outside sanitizer builds).
  if (testing::thread_allocation_sees_malloc()) {
    testing::AllocationCounter probe_count;
    { const Eigen::MatrixXd probe = Eigen::MatrixXd::Ones(20, 20); sink += probe(3, 3); }
    ASSERT_GT(probe_count.count(), 0u) << "malloc interposition is not active";
  }

  // The guard aborts at an allocating call with its stack; Eigen's own check as well.
  testing::AllocationGuard guard({.eigen = true});
  for (int m = 0; m < 200; ++m) {
    const double t = -0.5 + 4.0 * m / 199.0;
    for (int r = 0; r <= 3; ++r) {
      sink += s3.evaluate(t, r).sum() + s1.evaluate(t, r)[0];
      sink += s3.knot(m % 30, r).sum();
    }
    const SplineSegment seg = locate_segment(t, 0.1, 27);
    sink += basis_weights(seg.u, m % 4).sum() + knot_weights(m % 3, 0.1).sum();
  }
  sink += jerk_cost(q, 3, 0.1, grad.data());
  start_control_points<3>(Eigen::Vector3d::Ones(), Eigen::Vector3d::Ones(), Eigen::Vector3d::Ones(), 0.1, &head);
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_TRUE(std::isfinite(sink + head.sum()));
}

}  // namespace
}  // namespace apace

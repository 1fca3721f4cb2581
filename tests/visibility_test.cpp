// Visibility geometry: camera axes and thrust Jacobians, the sigmoid visibility model and
// its full gradient (p, acc, yaw), v3's yaw derivative, vertical and parallax angles, all
// against central finite differences on random states; NaN-freedom at degenerate inputs;
// hover sanity values; agreement with the exact pinhole frustum; no heap allocation.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <numbers>
#include <vector>

#include "apace/core/rng.hpp"
#include "apace/visibility/camera_axes.hpp"
#include "apace/visibility/visibility_model.hpp"
#include "support/alloc_counter.hpp"
#include "support/gradient_check.hpp"

namespace apace {
namespace {

using testing::max_gradient_error;
using testing::numeric_gradient;
constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;
const Eigen::Vector3d kGravityVec(0.0, 0.0, -kGravity_mps2);

Eigen::Vector3d random_unit(Rng& rng) {
  for (;;) {
    const Eigen::Vector3d v(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    const double n = v.norm();
    if (n > 0.1 && n <= 1.0) return v / n;
  }
}

struct State {
  Eigen::Vector3d p, acc;
  double yaw;
};

// |acc| up to 8 m/s^2 in a random direction, any yaw.
State random_state(Rng& rng) {
  return {Eigen::Vector3d(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(0, 3)),
          rng.uniform(0, 8) * random_unit(rng), rng.uniform(-kPi, kPi)};
}

// A feature 0.5 .. 6 m away: half of them near the optical axis, where v varies most.
Eigen::Vector3d random_feature(Rng& rng, const State& s, bool near_axis) {
  const CameraAxes ax = camera_axes(thrust_axis(s.acc), s.yaw);
  Eigen::Vector3d dir = random_unit(rng);
  if (near_axis) dir = (ax.n2 + 0.8 * dir).normalized();
  return s.p + rng.uniform(0.5, 6.0) * dir;
}


double scale_of(const std::vector<double>& num, double floor) {
  double s = floor;
  for (double v : num) s = std::max(s, 1e-3 * std::abs(v));
  return s;
}

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

// ---- camera axes -----------------------------------------------------------------------

TEST(CameraAxes, HoverAxesAndOrthonormality) {
  const CameraAxes ax = camera_axes(thrust_axis(Eigen::Vector3d::Zero()), 0.0);
  EXPECT_TRUE(ax.n1.isApprox(Eigen::Vector3d::UnitZ()));
  EXPECT_TRUE(ax.n2.isApprox(Eigen::Vector3d::UnitX()));
  EXPECT_TRUE(ax.n3.isApprox(Eigen::Vector3d::UnitY()));
  Rng rng(21);
  for (int i = 0; i < 100; ++i) {
    const State s = random_state(rng);
    const CameraAxes a = camera_axes(thrust_axis(s.acc), s.yaw);
    EXPECT_NEAR(a.n1.norm(), 1.0, 1e-12);
    EXPECT_NEAR(a.n2.norm(), 1.0, 1e-12);
    EXPECT_NEAR(a.n3.norm(), 1.0, 1e-12);
    EXPECT_NEAR(a.n1.dot(a.n2), 0.0, 1e-12);
    EXPECT_NEAR(a.n1.dot(a.n3), 0.0, 1e-12);
    EXPECT_NEAR(a.n2.cross(a.n3).dot(a.n1), 1.0, 1e-12) << "right-handed: forward x left = up";
    // The optical axis points along the yaw direction's horizontal component.
    EXPECT_GT(a.n2.dot(Eigen::Vector3d(std::cos(s.yaw), std::sin(s.yaw), 0.0)), 0.0);
  }
}

TEST(CameraAxes, ThrustJacobianMatchesFiniteDifferences) {
  Rng rng(22);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d a = rng.uniform(0, 8) * random_unit(rng);
    Eigen::Matrix3d jac;
    const Eigen::Vector3d n1 = thrust_axis(a, &jac);
    EXPECT_NEAR(n1.norm(), 1.0, 1e-12);
    EXPECT_TRUE(n1.isApprox((a - kGravityVec).normalized()));
    for (int r = 0; r < 3; ++r) {
      const auto f = [&](const std::vector<double>& x) { return thrust_axis(Eigen::Vector3d(x[0], x[1], x[2]))[r]; };
      const auto num = numeric_gradient(f, {a.x(), a.y(), a.z()});
      const std::vector<double> ana = {jac(r, 0), jac(r, 1), jac(r, 2)};
      // Absolute floor 1e-4: the Jacobian's entries are O(0.1) and finite differences of a
      // unit vector carry ~1e-11 rounding, more with fused multiply-adds (aarch64, where a
      // 1e-6 floor measured relative errors up to 1.8e-5 on near-zero entries).
      EXPECT_LT(max_gradient_error(ana, num, scale_of(num, 1e-4)), 1e-5);
    }
  }
}

TEST(CameraAxes, AxesJacobiansMatchFiniteDifferences) {
  Rng rng(23);
  for (int trial = 0; trial < 50; ++trial) {
    const State s = random_state(rng);
    const Eigen::Vector3d n1 = thrust_axis(s.acc);
    CameraAxesJacobians jac;
    const CameraAxes ax = camera_axes(n1, s.yaw, &jac);
    const CameraAxes plain = camera_axes(n1, s.yaw);
    EXPECT_TRUE(ax.n2.isApprox(plain.n2) && ax.n3.isApprox(plain.n3));
    for (int r = 0; r < 3; ++r) {
      // d/d n1 (n1 as a free 3-vector) and d/d yaw, for n2 and n3.
      for (int which = 0; which < 2; ++which) {
        const auto axis = [&](const CameraAxes& a) { return which == 0 ? a.n2[r] : a.n3[r]; };
        const auto f = [&](const std::vector<double>& x) {
          return axis(camera_axes(Eigen::Vector3d(x[0], x[1], x[2]), x[3]));
        };
        const auto num = numeric_gradient(f, {n1.x(), n1.y(), n1.z(), s.yaw});
        const Eigen::Matrix3d& dn = which == 0 ? jac.dn2_dn1 : jac.dn3_dn1;
        const Eigen::Vector3d& dy = which == 0 ? jac.dn2_dyaw : jac.dn3_dyaw;
        const std::vector<double> ana = {dn(r, 0), dn(r, 1), dn(r, 2), dy[r]};
        EXPECT_LT(max_gradient_error(ana, num, scale_of(num, 1e-8)), 1e-5) << "trial " << trial;
      }
    }
  }
}

TEST(CameraAxes, DegenerateInputsStayFinite) {
  // Free fall: a = g.
  Eigen::Matrix3d jac;
  const Eigen::Vector3d n1 = thrust_axis(kGravityVec, &jac);
  EXPECT_EQ(n1, Eigen::Vector3d::UnitZ());
  EXPECT_TRUE(jac.allFinite());
  // Thrust tilted 90 deg towards the yaw direction: n1 = ny.
  for (const double yaw : {0.0, 0.7, -2.5}) {
    const Eigen::Vector3d ny(std::cos(yaw), std::sin(yaw), 0.0);
    const Eigen::Vector3d n1t = thrust_axis(5.0 * ny + kGravityVec);
    EXPECT_TRUE(n1t.isApprox(ny));
    CameraAxesJacobians j;
    const CameraAxes ax = camera_axes(n1t, yaw, &j);
    EXPECT_TRUE(finite(ax.n2) && finite(ax.n3) && j.dn2_dn1.allFinite() && j.dn3_dn1.allFinite());
    EXPECT_TRUE(finite(j.dn2_dyaw) && finite(j.dn3_dyaw));
    EXPECT_NEAR(ax.n3.norm(), 1.0, 1e-9);
    EXPECT_NEAR(ax.n3.dot(n1t), 0.0, 1e-9);
  }
  const CameraAxes zero = camera_axes(Eigen::Vector3d::Zero(), 0.3);
  EXPECT_TRUE(finite(zero.n2) && finite(zero.n3));
}

// ---- angles ----------------------------------------------------------------------------

TEST(Angles, VerticalAngleValueAndGradient) {
  Rng rng(24);
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Vector3d n1 = random_unit(rng);
    const Eigen::Vector3d b = rng.uniform(0.2, 6.0) * random_unit(rng);
    Eigen::Vector3d dn, db;
    const double theta = vertical_angle(n1, b, &dn, &db);
    EXPECT_NEAR(theta, std::acos(n1.dot(b) / b.norm()), 1e-9);
    EXPECT_EQ(theta, vertical_angle(n1, b, nullptr, nullptr));
    const auto f = [&](const std::vector<double>& x) {
      return vertical_angle(Eigen::Vector3d(x[0], x[1], x[2]), Eigen::Vector3d(x[3], x[4], x[5]), nullptr, nullptr);
    };
    const auto num = numeric_gradient(f, {n1.x(), n1.y(), n1.z(), b.x(), b.y(), b.z()});
    const std::vector<double> ana = {dn.x(), dn.y(), dn.z(), db.x(), db.y(), db.z()};
    EXPECT_LT(max_gradient_error(ana, num, scale_of(num, 1e-8)), 1e-5);
  }
}

TEST(Angles, UnitAxisVerticalAngleMatchesTheGeneralOne) {
  Rng rng(34);
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Vector3d n1 = random_unit(rng);
    const Eigen::Vector3d b = rng.uniform(0.2, 6.0) * random_unit(rng);
    Eigen::Vector3d dn, db, dn_u, db_u;
    const double t = vertical_angle(n1, b, &dn, &db);
    EXPECT_NEAR(vertical_angle_unit(n1, b, &dn_u, &db_u), t, 1e-15);
    EXPECT_LT((dn - dn_u).norm(), 1e-9 * (1.0 + dn.norm()));
    EXPECT_LT((db - db_u).norm(), 1e-9 * (1.0 + db.norm()));
    EXPECT_EQ(vertical_angle_unit(n1, b, nullptr, nullptr), t);
  }
  const Eigen::Vector3d n1 = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d dn, db;
  EXPECT_EQ(vertical_angle_unit(n1, Eigen::Vector3d(0, 0, 2), &dn, &db), 0.0);
  EXPECT_TRUE(dn.isZero() && db.isZero());
  EXPECT_EQ(vertical_angle_unit(n1, Eigen::Vector3d::Zero(), &dn, &db), 0.0);
  EXPECT_TRUE(dn.isZero() && db.isZero());
}

TEST(Angles, ParallaxAngleValueAndGradient) {
  Rng rng(25);
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Vector3d f = Eigen::Vector3d(rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(0, 3));
    const Eigen::Vector3d p1 = f + rng.uniform(0.3, 5.0) * random_unit(rng);
    const Eigen::Vector3d p2 = f + rng.uniform(0.3, 5.0) * random_unit(rng);
    Eigen::Vector3d d1, d2;
    const double rho = parallax_angle(p1, p2, f, &d1, &d2);
    EXPECT_NEAR(rho, std::acos((p1 - f).normalized().dot((p2 - f).normalized())), 1e-7);
    const auto fn = [&](const std::vector<double>& x) {
      return parallax_angle(Eigen::Vector3d(x[0], x[1], x[2]), Eigen::Vector3d(x[3], x[4], x[5]), f, nullptr, nullptr);
    };
    const auto num = numeric_gradient(fn, {p1.x(), p1.y(), p1.z(), p2.x(), p2.y(), p2.z()});
    const std::vector<double> ana = {d1.x(), d1.y(), d1.z(), d2.x(), d2.y(), d2.z()};
    EXPECT_LT(max_gradient_error(ana, num, scale_of(num, 1e-8)), 1e-5);
  }
}

TEST(Angles, ParallelAndZeroVectorsGiveExactAnglesAndZeroGradients) {
  const Eigen::Vector3d n1 = Eigen::Vector3d(0.2, -0.3, 0.9).normalized();
  Eigen::Vector3d dn, db;
  // Feature straight above. Not exactly 0 everywhere: aarch64 GCC fuses multiply-adds.
  EXPECT_NEAR(vertical_angle(n1, 2.0 * n1, &dn, &db), 0.0, 1e-15);
  EXPECT_TRUE(finite(dn) && finite(db));
  EXPECT_NEAR(vertical_angle(n1, -3.0 * n1, &dn, &db), kPi, 1e-15);
  EXPECT_TRUE(finite(dn) && finite(db));
  EXPECT_EQ(vertical_angle(n1, Eigen::Vector3d::Zero(), &dn, &db), 0.0);  // feature at the camera
  EXPECT_TRUE(dn.isZero() && db.isZero());
  EXPECT_EQ(vertical_angle(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), &dn, &db), 0.0);

  const Eigen::Vector3d f(1, 2, 3);
  Eigen::Vector3d d1, d2;
  EXPECT_NEAR(parallax_angle(f + n1, f + 4.0 * n1, f, &d1, &d2), 0.0, 1e-12);
  EXPECT_TRUE(finite(d1) && finite(d2));
  EXPECT_NEAR(parallax_angle(f + n1, f - 2.0 * n1, f, &d1, &d2), kPi, 1e-12);
  EXPECT_EQ(parallax_angle(Eigen::Vector3d(2, 0, 0), Eigen::Vector3d(5, 0, 0), Eigen::Vector3d::Zero(), &d1, &d2), 0.0);
  EXPECT_TRUE(d1.isZero() && d2.isZero());
  EXPECT_TRUE(finite(d1) && finite(d2));
  EXPECT_EQ(parallax_angle(f, f, f, &d1, &d2), 0.0);
  EXPECT_TRUE(d1.isZero() && d2.isZero());
}

// ---- visibility model ------------------------------------------------------------------

TEST(VisibilityModel, FromFovAngles) {
  const VisibilityParams p = VisibilityParams::from_fov(90 * kDeg, 60 * kDeg, 4.0);
  EXPECT_NEAR(p.alpha1_rad, 60 * kDeg, 1e-12);
  EXPECT_NEAR(p.alpha2_rad, 90 * kDeg, 1e-12);
  EXPECT_NEAR(p.alpha3_rad, 45 * kDeg, 1e-12);
  EXPECT_NEAR(p.alpha1_para_rad, (kPi - 48 * kDeg) / 2, 1e-12);
  EXPECT_EQ(p.depth_m, 4.0);
  EXPECT_EQ(p.k1, 40.0);
  EXPECT_EQ(p.k2, 10.0);
  EXPECT_EQ(p.k3, 20.0);
  EXPECT_EQ(p.k1_para, 60.0);
  const VisibilityParams d;
  const VisibilityParams d435 = VisibilityParams::from_fov(86 * kDeg, 57 * kDeg, 5.0);
  EXPECT_NEAR(d.alpha1_rad, d435.alpha1_rad, 1e-15);
  EXPECT_NEAR(d.alpha3_rad, d435.alpha3_rad, 1e-15);
  EXPECT_NEAR(d.alpha1_para_rad, d435.alpha1_para_rad, 1e-15);
}

TEST(VisibilityModel, FactorsFollowThePaperFormulas) {
  const VisibilityParams params;
  Rng rng(26);
  for (int trial = 0; trial < 50; ++trial) {
    const State s = random_state(rng);
    const Eigen::Vector3d f = random_feature(rng, s, trial % 2 == 0);
    const CameraAxes ax = camera_axes(thrust_axis(s.acc), s.yaw);
    const Eigen::Vector3d b = f - s.p;
    const auto sig = [](double x) { return 1.0 / (1.0 + std::exp(-x)); };
    const double v1 = sig(params.k1 * (ax.n1.cross(b).norm() / b.norm() - std::sin(params.alpha1_rad)));
    const double v2 = sig(params.k2 * (ax.n2.dot(b) / b.norm() - std::cos(params.alpha2_rad)));
    const double v3 = sig(params.k3 * (ax.n3.cross(b).norm() / b.norm() - std::sin(params.alpha3_rad)));
    const VisibilityFactors fac = visibility_factors(params, ax, s.p, f);
    EXPECT_NEAR(fac.v1, v1, 1e-12);
    EXPECT_NEAR(fac.v2, v2, 1e-12);
    EXPECT_NEAR(fac.v3, v3, 1e-12);
    EXPECT_NEAR(fac.v(), v1 * v2 * v3, 1e-12);
    EXPECT_NEAR(visibility(params, s.p, s.acc, s.yaw, f, nullptr), fac.v(), 1e-12);
    VisibilityGradient g;
    EXPECT_NEAR(visibility(params, s.p, s.acc, s.yaw, f, &g), fac.v(), 1e-12);
    double dyaw = 0.0;
    EXPECT_NEAR(v3_and_yaw_derivative(params, ax.n1, s.yaw, b, &dyaw), v3, 1e-12);
    EXPECT_NEAR(v3_and_yaw_derivative(params, ax.n1, s.yaw, b, nullptr), v3, 1e-12);
  }
}

TEST(VisibilityModel, FullGradientMatchesFiniteDifferences) {
  const VisibilityParams params;
  Rng rng(27);
  int informative = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const State s = random_state(rng);
    const Eigen::Vector3d f = random_feature(rng, s, trial % 3 != 0);
    VisibilityGradient g;
    const double v = visibility(params, s.p, s.acc, s.yaw, f, &g);
    if (v > 0.05 && v < 0.95) ++informative;
    const auto fn = [&](const std::vector<double>& x) {
      return visibility(params, Eigen::Vector3d(x[0], x[1], x[2]), Eigen::Vector3d(x[3], x[4], x[5]), x[6], f, nullptr);
    };
    const auto num = numeric_gradient(
        fn, {s.p.x(), s.p.y(), s.p.z(), s.acc.x(), s.acc.y(), s.acc.z(), s.yaw}, 1e-6);
    const std::vector<double> ana = {g.d_p.x(), g.d_p.y(), g.d_p.z(), g.d_acc.x(), g.d_acc.y(), g.d_acc.z(), g.d_yaw};
    EXPECT_LT(max_gradient_error(ana, num, scale_of(num, 1e-7)), 1e-4) << "trial " << trial << " v " << v;
  }
  EXPECT_GT(informative, 30) << "the random states must exercise the sigmoids' slopes";
}

TEST(VisibilityModel, V3YawDerivativeMatchesFiniteDifferences) {
  const VisibilityParams params;
  Rng rng(28);
  for (int trial = 0; trial < 200; ++trial) {
    const State s = random_state(rng);
    const Eigen::Vector3d n1 = thrust_axis(s.acc);
    const Eigen::Vector3d b = random_feature(rng, s, trial % 2 == 0) - s.p;
    double d = 0.0;
    v3_and_yaw_derivative(params, n1, s.yaw, b, &d);
    const auto fn = [&](const std::vector<double>& x) { return v3_and_yaw_derivative(params, n1, x[0], b, nullptr); };
    const auto num = numeric_gradient(fn, {s.yaw});
    EXPECT_LT(max_gradient_error({d}, num, scale_of(num, 1e-7)), 1e-4) << "trial " << trial;
  }
}

TEST(VisibilityModel, NoNaNAtDegenerateInputs) {
  const VisibilityParams params;
  Rng rng(29);
  for (int trial = 0; trial < 20; ++trial) {
    State s = random_state(rng);
    if (trial == 0) s.acc = kGravityVec;  // free fall
    if (trial == 1) s.acc = 5.0 * Eigen::Vector3d(std::cos(s.yaw), std::sin(s.yaw), 0.0) + kGravityVec;  // n1 = ny
    const CameraAxes ax = camera_axes(thrust_axis(s.acc), s.yaw);
    const std::vector<Eigen::Vector3d> features = {
        s.p,                    // at the camera
        s.p + 2.0 * ax.n1,      // straight above along n1
        s.p - 1.5 * ax.n1,      // straight below
        s.p + 3.0 * ax.n2,      // on the optical axis (parallel to n2)
        s.p + 1e-13 * ax.n3,    // closer than the norm floor
        s.p + 2.0 * ax.n3,      // parallel to n3
    };
    for (const Eigen::Vector3d& f : features) {
      VisibilityGradient g;
      const double v = visibility(params, s.p, s.acc, s.yaw, f, &g);
      EXPECT_TRUE(std::isfinite(v) && v >= 0.0 && v <= 1.0);
      EXPECT_TRUE(finite(g.d_p) && finite(g.d_acc) && std::isfinite(g.d_yaw));
      const VisibilityFactors fac = visibility_factors(params, ax, s.p, f);
      EXPECT_TRUE(std::isfinite(fac.v1) && std::isfinite(fac.v2) && std::isfinite(fac.v3));
      double d = 0.0;
      EXPECT_TRUE(std::isfinite(v3_and_yaw_derivative(params, ax.n1, s.yaw, f - s.p, &d)) && std::isfinite(d));
      Eigen::Vector3d dn, db;
      EXPECT_TRUE(std::isfinite(vertical_angle(ax.n1, f - s.p, &dn, &db)) && finite(dn) && finite(db));
    }
    EXPECT_LT(visibility(params, s.p, s.acc, s.yaw, s.p, nullptr), 1e-3) << "a feature at the camera is not seen";
  }
}

TEST(VisibilityModel, HoverSanity) {
  const VisibilityParams params;  // D435 86 x 57 deg
  const Eigen::Vector3d p(1, 2, 1.5), a = Eigen::Vector3d::Zero();
  const double yaw = 0.0;  // looking along +x
  const auto v = [&](const Eigen::Vector3d& rel) { return visibility(params, p, a, yaw, p + rel, nullptr); };
  EXPECT_GT(v(Eigen::Vector3d(3, 0, 0)), 0.95) << "straight ahead";
  EXPECT_LT(v(Eigen::Vector3d(-3, 0, 0)), 0.01) << "behind";
  EXPECT_LT(v(3.0 * Eigen::Vector3d(std::cos(45 * kDeg), 0, std::sin(45 * kDeg))), 0.02) << "above the vertical FoV";
  EXPECT_LT(v(3.0 * Eigen::Vector3d(std::cos(45 * kDeg), 0, -std::sin(45 * kDeg))), 0.02) << "below the vertical FoV";
  EXPECT_LT(v(3.0 * Eigen::Vector3d(std::cos(65 * kDeg), std::sin(65 * kDeg), 0)), 0.02) << "left of the horizontal FoV";
  EXPECT_LT(v(3.0 * Eigen::Vector3d(std::cos(65 * kDeg), -std::sin(65 * kDeg), 0)), 0.02) << "right of it";
  EXPECT_GT(v(3.0 * Eigen::Vector3d(std::cos(30 * kDeg), std::sin(30 * kDeg), 0)), 0.9) << "well inside, left";
  // Yaw turns the camera: the same feature ahead at yaw 0 is behind at yaw pi.
  EXPECT_LT(visibility(params, p, a, kPi, p + Eigen::Vector3d(3, 0, 0), nullptr), 0.01);
}

TEST(InFrustum, ExactPinholeTest) {
  const CameraAxes ax = camera_axes(Eigen::Vector3d::UnitZ(), 0.0);
  const Eigen::Vector3d p = Eigen::Vector3d::Zero();
  const double h = 86 * kDeg, v = 57 * kDeg, depth = 5.0;
  EXPECT_TRUE(in_frustum(ax, p, Eigen::Vector3d(3, 0, 0), h, v, depth));
  EXPECT_FALSE(in_frustum(ax, p, Eigen::Vector3d(-3, 0, 0), h, v, depth));
  EXPECT_FALSE(in_frustum(ax, p, Eigen::Vector3d(6, 0, 0), h, v, depth)) << "beyond depth";
  EXPECT_FALSE(in_frustum(ax, p, Eigen::Vector3d::Zero(), h, v, depth)) << "at the camera: not in front";
  // Corners of the pinhole image (tan-angles), just inside and just outside.
  const double ty = std::tan(0.5 * h), tz = std::tan(0.5 * v);
  EXPECT_TRUE(in_frustum(ax, p, Eigen::Vector3d(2, 0.99 * 2 * ty, 0.99 * 2 * tz), h, v, depth));
  EXPECT_FALSE(in_frustum(ax, p, Eigen::Vector3d(2, 1.01 * 2 * ty, 0), h, v, depth));
  EXPECT_FALSE(in_frustum(ax, p, Eigen::Vector3d(2, 0, -1.01 * 2 * tz), h, v, depth));
  // Yawed and tilted cameras: use the camera frame.
  Rng rng(30);
  for (int i = 0; i < 100; ++i) {
    const State s = random_state(rng);
    const CameraAxes a2 = camera_axes(thrust_axis(s.acc), s.yaw);
    const Eigen::Vector3d f = s.p + 2.0 * a2.n2 + 0.3 * a2.n3 - 0.2 * a2.n1;
    EXPECT_TRUE(in_frustum(a2, s.p, f, h, v, depth));
    EXPECT_FALSE(in_frustum(a2, s.p, s.p - 2.0 * a2.n2, h, v, depth));
  }
}

// The sigmoid model (v > 0.5) and the exact frustum agree away from the frustum's faces.
TEST(InFrustum, SigmoidModelAgreesWithTheExactFrustum) {
  const VisibilityParams params;
  const double h = 86 * kDeg, v = 57 * kDeg, band = 2 * kDeg;
  Rng rng(31);
  int considered = 0, agree = 0, inside = 0, inside_agree = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const State s = random_state(rng);
    const CameraAxes ax = camera_axes(thrust_axis(s.acc), s.yaw);
    // Front hemisphere mostly, within depth.
    Eigen::Vector3d dir = random_unit(rng);
    if (trial % 4 != 0 && dir.dot(ax.n2) < 0.0) dir -= 2.0 * dir.dot(ax.n2) * ax.n2;
    const Eigen::Vector3d f = s.p + rng.uniform(0.3, 0.99 * params.depth_m) * dir;
    const Eigen::Vector3d b = f - s.p;
    const double x = ax.n2.dot(b), y = ax.n3.dot(b), z = ax.n1.dot(b);
    const double ha = std::atan2(std::abs(y), x), va = std::atan2(std::abs(z), x);
    const double theta2 = std::acos(std::clamp(x / b.norm(), -1.0, 1.0));
    const bool near_face = std::abs(ha - 0.5 * h) < band || std::abs(va - 0.5 * v) < band ||
                           std::abs(theta2 - 0.5 * kPi) < band;
    if (near_face) continue;
    const bool exact = in_frustum(ax, s.p, f, h, v, params.depth_m);
    const bool model = visibility(params, s.p, s.acc, s.yaw, f, nullptr) > 0.5;
    ++considered;
    agree += exact == model;
    if (exact) {
      ++inside;
      inside_agree += model;
    }
  }
  ASSERT_GT(considered, 5000);
  ASSERT_GT(inside, 1000);
  const double rate = static_cast<double>(agree) / considered;
  const double inside_rate = static_cast<double>(inside_agree) / inside;
  EXPECT_GT(rate, 0.9);
  EXPECT_GT(inside_rate, 0.9);
  std::printf("agreement %.4f over %d features; truly visible seen by the model %.4f of %d\n", rate, considered,
              inside_rate, inside);
}

TEST(Covisibility, SumsProductsOverFeaturesWithinDepthOfBoth) {
  const VisibilityParams params;
  Rng rng(32);
  const State s1 = random_state(rng);
  State s2 = s1;
  s2.p += Eigen::Vector3d(0.5, 0.2, 0.0);
  s2.yaw += 0.2;
  std::vector<Eigen::Vector3d> features;
  for (int i = 0; i < 300; ++i) features.push_back(random_feature(rng, s1, i % 2 == 0) + Eigen::Vector3d(0, 0, 0));
  features.push_back(s1.p + 7.0 * camera_axes(thrust_axis(s1.acc), s1.yaw).n2);  // seen but beyond depth
  double expected = 0.0;
  for (const auto& f : features) {
    if ((f - s1.p).norm() > params.depth_m || (f - s2.p).norm() > params.depth_m) continue;
    expected += visibility(params, s1.p, s1.acc, s1.yaw, f, nullptr) * visibility(params, s2.p, s2.acc, s2.yaw, f, nullptr);
  }
  const double mu = covisibility(params, s1.p, s1.acc, s1.yaw, s2.p, s2.acc, s2.yaw, features);
  EXPECT_NEAR(mu, expected, 1e-9);
  EXPECT_GT(mu, 1.0);
  EXPECT_NEAR(covisibility(params, s2.p, s2.acc, s2.yaw, s1.p, s1.acc, s1.yaw, features), mu, 1e-9);
  EXPECT_EQ(covisibility(params, s1.p, s1.acc, s1.yaw, s2.p, s2.acc, s2.yaw, {}), 0.0);
  // Turning the second camera around loses almost all covisibility.
  EXPECT_LT(covisibility(params, s1.p, s1.acc, s1.yaw, s2.p, s2.acc, s2.yaw + kPi, features), 0.2 * mu);
}

TEST(VisibilityModel, EvaluationAllocatesNothing) {
  const VisibilityParams params;
  Rng rng(33);
  std::vector<State> states;
  std::vector<Eigen::Vector3d> features;
  for (int i = 0; i < 100; ++i) {
    states.push_back(random_state(rng));
    features.push_back(random_feature(rng, states.back(), true));
  }
  double sum = 0.0;
  const testing::AllocationCounter counter;
  for (int i = 0; i < 100; ++i) {
    const State& s = states[static_cast<std::size_t>(i)];
    VisibilityGradient g;
    sum += visibility(params, s.p, s.acc, s.yaw, features[static_cast<std::size_t>(i)], &g);
    double d = 0.0;
    sum += v3_and_yaw_derivative(params, thrust_axis(s.acc), s.yaw, features[static_cast<std::size_t>(i)] - s.p, &d);
    Eigen::Vector3d a, b;
    sum += vertical_angle(thrust_axis(s.acc), features[static_cast<std::size_t>(i)] - s.p, &a, &b);
    sum += parallax_angle(s.p, s.p + Eigen::Vector3d(0.1, 0, 0), features[static_cast<std::size_t>(i)], &a, &b);
    sum += in_frustum(camera_axes(thrust_axis(s.acc), s.yaw), s.p, features[static_cast<std::size_t>(i)], 1.5, 1.0, 5.0);
  }
  sum += covisibility(params, states[0].p, states[0].acc, states[0].yaw, states[1].p, states[1].acc, states[1].yaw,
                      features);
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_GT(sum, 0.0);
}

}  // namespace
}  // namespace apace

// IMU preintegration: the analytic end state of a smooth motion, agreement with a fine RK4
// integration of the same (noisy, biased) samples, bias Jacobians against finite differences,
// the covariance's shape and growth, bad input, and no allocation while integrating.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "apace/core/rng.hpp"
#include "apace/vio/imu_preintegration.hpp"
#include "support/alloc_counter.hpp"

namespace apace {
namespace {

const Eigen::Vector3d kGravity(0.0, 0.0, -9.81);

struct Sample {
  double t;
  Eigen::Vector3d accel;
  Eigen::Vector3d gyro;
};

// A helix (radius 2 m, 0.8 rad/s, climbing 0.5 m/s) flown with yaw, pitch and roll varying
// smoothly: the state and the ideal IMU readings in closed form.
struct Helix {
  static constexpr double r = 2.0, w = 0.8, climb = 0.5;

  static NavState state(double t) {
    NavState s;
    s.p = {r * std::cos(w * t), r * std::sin(w * t), climb * t + 1.0};
    s.v = {-r * w * std::sin(w * t), r * w * std::cos(w * t), climb};
    s.R = (Eigen::AngleAxisd(yaw(t), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch(t), Eigen::Vector3d::UnitY()) *
           Eigen::AngleAxisd(roll(t), Eigen::Vector3d::UnitX()))
              .toRotationMatrix();
    return s;
  }
  static Eigen::Vector3d accel_world(double t) {
    return {-r * w * w * std::cos(w * t), -r * w * w * std::sin(w * t), 0.0};
  }
  static double yaw(double t) { return 0.3 + 0.8 * t; }
  static double pitch(double t) { return 0.2 * std::sin(1.3 * t); }
  static double roll(double t) { return 0.1 + 0.15 * std::cos(0.9 * t); }
  static Eigen::Vector3d body_rate(double t) {
    const Eigen::Matrix3d Ry = Eigen::AngleAxisd(pitch(t), Eigen::Vector3d::UnitY()).toRotationMatrix();
    const Eigen::Matrix3d Rx = Eigen::AngleAxisd(roll(t), Eigen::Vector3d::UnitX()).toRotationMatrix();
    const double yaw_rate = 0.8, pitch_rate = 0.2 * 1.3 * std::cos(1.3 * t), roll_rate = -0.15 * 0.9 * std::sin(0.9 * t);
    return Rx.transpose() * Ry.transpose() * Eigen::Vector3d(0, 0, yaw_rate) +
           Rx.transpose() * Eigen::Vector3d(0, pitch_rate, 0) + Eigen::Vector3d(roll_rate, 0, 0);
  }
  static Sample sample(double t) {
    return {t, state(t).R.transpose() * (accel_world(t) - kGravity), body_rate(t)};
  }
};

std::vector<Sample> helix_samples(double rate_hz, double duration_s) {
  std::vector<Sample> out;
  const int n = static_cast<int>(std::lround(duration_s * rate_hz));
  for (int k = 0; k <= n; ++k) out.push_back(Helix::sample(k / rate_hz));
  return out;
}

ImuPreintegration preintegrate(const std::vector<Sample>& samples, const ImuBias& bias = {},
                               const ImuPreintegrationNoise& noise = {}) {
  auto pre = ImuPreintegration::create(noise, bias);
  EXPECT_TRUE(pre.has_value());
  for (const Sample& s : samples) EXPECT_TRUE(pre->integrate(s.t, s.accel, s.gyro).has_value());
  return *pre;
}

double angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

Eigen::Vector3d log_so3(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

TEST(ImuPreintegration, MatchesTheAnalyticEndStateOfAHelix) {
  const double T = 2.0;
  const ImuPreintegration pre = preintegrate(helix_samples(400.0, T));
  EXPECT_EQ(pre.intervals(), 800);
  EXPECT_NEAR(pre.dt_s(), T, 1e-12);
  const NavState end = predict_nav_state(Helix::state(0.0), pre.deltas(), kGravity);
  const NavState truth = Helix::state(T);
  EXPECT_LT(angle_between(end.R, truth.R), 1e-6);
  EXPECT_LT((end.v - truth.v).norm(), 5e-6);
  EXPECT_LT((end.p - truth.p).norm(), 5e-6);

  // The deltas alone: the relative motion expressed in the first body frame.
  const NavState s0 = Helix::state(0.0);
  const Eigen::Vector3d dp_true = s0.R.transpose() * (truth.p - s0.p - s0.v * T - 0.5 * kGravity * T * T);
  EXPECT_LT((pre.deltas().dp - dp_true).norm(), 5e-6);
}

// The reference: RK4 with 16 substeps per sample interval of dR/dt = R [w(t)]x, dv/dt = R a(t),
// dp/dt = v, the bias-corrected samples interpolated linearly.
ImuDeltas rk4_reference(const std::vector<Sample>& samples, const ImuBias& bias) {
  struct Y {
    Eigen::Matrix3d R;
    Eigen::Vector3d v, p;
  };
  const auto deriv = [](const Y& y, const Eigen::Vector3d& a, const Eigen::Vector3d& w) {
    Eigen::Matrix3d W;
    W << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
    return Y{y.R * W, y.R * a, y.v};
  };
  const auto add = [](const Y& y, const Y& d, double h) { return Y{y.R + h * d.R, y.v + h * d.v, y.p + h * d.p}; };
  Y y{Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  constexpr int kSub = 16;
  for (std::size_t k = 0; k + 1 < samples.size(); ++k) {
    const Sample& s0 = samples[k];
    const Sample& s1 = samples[k + 1];
    const double h = (s1.t - s0.t) / kSub;
    const auto input = [&](double u) {  // u in [0, 1] across the interval
      return std::pair<Eigen::Vector3d, Eigen::Vector3d>{(1 - u) * s0.accel + u * s1.accel - bias.accel_mps2,
                                                         (1 - u) * s0.gyro + u * s1.gyro - bias.gyro_radps};
    };
    for (int i = 0; i < kSub; ++i) {
      const auto [a0, w0] = input(double(i) / kSub);
      const auto [am, wm] = input((i + 0.5) / kSub);
      const auto [a1, w1] = input(double(i + 1) / kSub);
      const Y k1 = deriv(y, a0, w0);
      const Y k2 = deriv(add(y, k1, h / 2), am, wm);
      const Y k3 = deriv(add(y, k2, h / 2), am, wm);
      const Y k4 = deriv(add(y, k3, h), a1, w1);
      y = Y{y.R + h / 6 * (k1.R + 2 * k2.R + 2 * k3.R + k4.R), y.v + h / 6 * (k1.v + 2 * k2.v + 2 * k3.v + k4.v),
            y.p + h / 6 * (k1.p + 2 * k2.p + 2 * k3.p + k4.p)};
    }
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(y.R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return ImuDeltas{svd.matrixU() * svd.matrixV().transpose(), y.v, y.p, samples.back().t - samples.front().t};
}

TEST(ImuPreintegration, MatchesAFineRk4IntegrationOfNoisyBiasedSamples) {
  std::vector<Sample> samples = helix_samples(400.0, 1.5);
  Rng rng(7);
  const ImuBias bias{{0.08, -0.05, 0.12}, {0.01, -0.02, 0.015}};
  for (Sample& s : samples) {
    for (int i = 0; i < 3; ++i) {
      s.accel[i] += bias.accel_mps2[i] + 0.04 * rng.normal();
      s.gyro[i] += bias.gyro_radps[i] + 0.005 * rng.normal();
    }
  }
  const ImuDeltas d = preintegrate(samples, bias).deltas();
  const ImuDeltas ref = rk4_reference(samples, bias);
  EXPECT_LT(angle_between(d.dR, ref.dR), 1e-6);
  EXPECT_LT((d.dv - ref.dv).norm(), 5e-6);
  EXPECT_LT((d.dp - ref.dp).norm(), 5e-6);
  EXPECT_GT(d.dp.norm(), 1.0);  // a real motion, not two zero vectors agreeing
}

TEST(ImuPreintegration, BiasJacobiansMatchFiniteDifferences) {
  const std::vector<Sample> samples = helix_samples(400.0, 1.0);
  const ImuBias b0{{0.05, -0.03, 0.02}, {0.01, -0.02, 0.015}};
  const ImuPreintegration pre = preintegrate(samples, b0);
  const ImuDeltas d0 = pre.deltas();
  constexpr double eps = 1e-6;
  for (int j = 0; j < 6; ++j) {
    ImuBias plus = b0, minus = b0;
    Eigen::Vector3d& bp = j < 3 ? plus.gyro_radps : plus.accel_mps2;
    Eigen::Vector3d& bm = j < 3 ? minus.gyro_radps : minus.accel_mps2;
    bp[j % 3] += eps;
    bm[j % 3] -= eps;
    const ImuDeltas dp = preintegrate(samples, plus).deltas();
    const ImuDeltas dm = preintegrate(samples, minus).deltas();
    const Eigen::Vector3d fd_R = (log_so3(d0.dR.transpose() * dp.dR) - log_so3(d0.dR.transpose() * dm.dR)) / (2 * eps);
    const Eigen::Vector3d fd_v = (dp.dv - dm.dv) / (2 * eps);
    const Eigen::Vector3d fd_p = (dp.dp - dm.dp) / (2 * eps);
    SCOPED_TRACE(j);
    if (j < 3) {
      EXPECT_LT((fd_R - pre.dR_dbg().col(j)).norm(), 1e-6);
      EXPECT_LT((fd_v - pre.dv_dbg().col(j)).norm(), 1e-6);
      EXPECT_LT((fd_p - pre.dp_dbg().col(j)).norm(), 1e-6);
    } else {
      EXPECT_LT(fd_R.norm(), 1e-6);  // the accelerometer bias does not rotate
      EXPECT_LT((fd_v - pre.dv_dba().col(j - 3)).norm(), 1e-6);
      EXPECT_LT((fd_p - pre.dp_dba().col(j - 3)).norm(), 1e-6);
    }
  }
  EXPECT_GT(pre.dR_dbg().norm(), 0.5);  // non-trivial Jacobians
  EXPECT_GT(pre.dp_dbg().norm(), 0.5);
}

TEST(ImuPreintegration, FirstOrderBiasCorrectionApproximatesReintegration) {
  const std::vector<Sample> samples = helix_samples(400.0, 1.0);
  const ImuBias b0{{0.05, -0.03, 0.02}, {0.01, -0.02, 0.015}};
  const ImuBias b1{{0.07, -0.01, 0.01}, {0.012, -0.023, 0.013}};
  const ImuPreintegration pre = preintegrate(samples, b0);
  const ImuDeltas exact = preintegrate(samples, b1).deltas();
  const ImuDeltas corrected = pre.deltas(b1);
  const ImuDeltas stale = pre.deltas();
  EXPECT_LT(angle_between(corrected.dR, exact.dR), 0.01 * angle_between(stale.dR, exact.dR));
  EXPECT_LT((corrected.dv - exact.dv).norm(), 0.01 * (stale.dv - exact.dv).norm());
  EXPECT_LT((corrected.dp - exact.dp).norm(), 0.01 * (stale.dp - exact.dp).norm());
}

bool positive_definite(const ImuPreintegration::Matrix9d& m) {
  const Eigen::SelfAdjointEigenSolver<ImuPreintegration::Matrix9d> eig(m);
  return eig.info() == Eigen::Success && eig.eigenvalues().minCoeff() > 0;
}

TEST(ImuPreintegration, CovarianceIsSymmetricPositiveDefiniteAndGrows) {
  auto pre = ImuPreintegration::create({});
  ASSERT_TRUE(pre.has_value());
  const std::vector<Sample> samples = helix_samples(400.0, 2.0);
  double last_trace[3] = {0, 0, 0};
  for (std::size_t k = 0; k < samples.size(); ++k) {
    ASSERT_TRUE(pre->integrate(samples[k].t, samples[k].accel, samples[k].gyro).has_value());
    const ImuPreintegration::Matrix9d& P = pre->covariance();
    for (int b = 0; b < 3; ++b) {
      const double tr = P.block<3, 3>(3 * b, 3 * b).trace();
      if (k > 0) {
        ASSERT_GT(tr, last_trace[b]) << "block " << b << " at sample " << k;
      }
      last_trace[b] = tr;
    }
  }
  const ImuPreintegration::Matrix9d& P = pre->covariance();
  EXPECT_LE((P - P.transpose()).norm(), 1e-12 * P.norm());
  EXPECT_TRUE(positive_definite(P));
}

// Monte Carlo: the spread of the deltas of noisy samples (white noise of sigma =
// density * sqrt(rate) per sample, as a sensor gives) against the predicted covariance. The
// gyro noise is large so that the tilt error's effect on v and p (the cross terms) dominates.
TEST(ImuPreintegration, CovarianceMatchesTheMonteCarloSpreadOfNoisySamples) {
  const double rate = 400.0;
  const ImuPreintegrationNoise noise{.accel_noise_density_mps2_per_sqrt_hz = 0.01,
                                     .gyro_noise_density_radps_per_sqrt_hz = 0.01};
  const std::vector<Sample> clean = helix_samples(rate, 0.5);
  const ImuPreintegration nominal = preintegrate(clean, {}, noise);
  const ImuDeltas d0 = nominal.deltas();
  ImuPreintegration::Matrix9d spread = ImuPreintegration::Matrix9d::Zero();
  const int runs = 1000;
  Rng rng(99);
  auto pre = ImuPreintegration::create(noise);
  ASSERT_TRUE(pre.has_value());
  bool ok = true;
  for (int r = 0; r < runs; ++r) {
    pre->reset({});
    for (const Sample& s : clean) {
      Eigen::Vector3d a = s.accel, w = s.gyro;
      for (int i = 0; i < 3; ++i) w[i] += noise.gyro_noise_density_radps_per_sqrt_hz * std::sqrt(rate) * rng.normal();
      for (int i = 0; i < 3; ++i) a[i] += noise.accel_noise_density_mps2_per_sqrt_hz * std::sqrt(rate) * rng.normal();
      ok = pre->integrate(s.t, a, w).has_value() && ok;
    }
    const ImuDeltas d = pre->deltas();
    Eigen::Matrix<double, 9, 1> e;
    e << log_so3(d0.dR.transpose() * d.dR), d.dv - d0.dv, d.dp - d0.dp;
    spread += e * e.transpose() / runs;
  }
  ASSERT_TRUE(ok);
  // Whitened by the prediction the spread is the identity, up to the sampling error
  // (about 2 sqrt(9 / runs) = 0.19 on the extreme eigenvalues).
  const Eigen::LLT<ImuPreintegration::Matrix9d> llt(nominal.covariance());
  ASSERT_EQ(llt.info(), Eigen::Success);
  const ImuPreintegration::Matrix9d L_inv = llt.matrixL().solve(ImuPreintegration::Matrix9d::Identity());
  const ImuPreintegration::Matrix9d whitened = L_inv * spread * L_inv.transpose();
  const Eigen::SelfAdjointEigenSolver<ImuPreintegration::Matrix9d> eig(whitened);
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.7) << eig.eigenvalues().transpose();
  EXPECT_LT(eig.eigenvalues().maxCoeff(), 1.3) << eig.eigenvalues().transpose();
}

TEST(ImuPreintegration, StationaryRotationCovarianceIsTheIntegratedGyroNoise) {
  ImuPreintegrationNoise noise;
  noise.gyro_noise_density_radps_per_sqrt_hz = 3e-4;
  noise.accel_noise_density_mps2_per_sqrt_hz = 2e-3;
  auto pre = ImuPreintegration::create(noise);
  ASSERT_TRUE(pre.has_value());
  for (int k = 0; k <= 400; ++k) ASSERT_TRUE(pre->integrate(k / 400.0, {0, 0, 9.81}, Eigen::Vector3d::Zero()).has_value());
  const double var_phi = 3e-4 * 3e-4 * 1.0;
  EXPECT_LT((pre->covariance().block<3, 3>(0, 0) - var_phi * Eigen::Matrix3d::Identity()).norm(), 1e-9 * var_phi);
  // The velocity gets at least the integrated accelerometer noise (plus tilt from the gyro).
  for (int i = 3; i < 6; ++i) EXPECT_GE(pre->covariance()(i, i), 2e-3 * 2e-3 * 1.0 * (1 - 1e-9));
  EXPECT_TRUE(positive_definite(pre->covariance()));
}

TEST(ImuPreintegration, RejectsBadSamplesAndKeepsItsState) {
  auto pre = ImuPreintegration::create({});
  ASSERT_TRUE(pre.has_value());
  const Sample s0 = Helix::sample(0.0), s1 = Helix::sample(0.0025), s2 = Helix::sample(0.005);
  ASSERT_TRUE(pre->integrate(s0.t, s0.accel, s0.gyro).has_value());
  ASSERT_TRUE(pre->integrate(s1.t, s1.accel, s1.gyro).has_value());
  const ImuDeltas before = pre->deltas();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();

  const auto expect_rejected = [&](const Status& st) {
    ASSERT_FALSE(st.has_value());
    EXPECT_EQ(st.error().code, ErrorCode::kInvalidArgument);
  };
  expect_rejected(pre->integrate(s2.t, {nan, 0, 9.81}, s2.gyro));
  expect_rejected(pre->integrate(s2.t, s2.accel, {0, inf, 0}));
  expect_rejected(pre->integrate(nan, s2.accel, s2.gyro));
  expect_rejected(pre->integrate(s1.t, s2.accel, s2.gyro));  // same time
  expect_rejected(pre->integrate(s0.t, s2.accel, s2.gyro));  // back in time
  EXPECT_EQ(pre->intervals(), 1);
  EXPECT_EQ(pre->deltas().dv, before.dv);
  EXPECT_EQ(pre->deltas().dR, before.dR);
  EXPECT_TRUE(pre->integrate(s2.t, s2.accel, s2.gyro).has_value());
  EXPECT_EQ(pre->intervals(), 2);

  EXPECT_FALSE(ImuPreintegration::create({.accel_noise_density_mps2_per_sqrt_hz = 0.0}).has_value());
  EXPECT_FALSE(ImuPreintegration::create({.gyro_noise_density_radps_per_sqrt_hz = -1.0}).has_value());
  const auto bad = ImuPreintegration::create({.gyro_noise_density_radps_per_sqrt_hz = nan});
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.error().message.find("gyro_noise_density_radps_per_sqrt_hz"), std::string::npos);
}

TEST(ImuPreintegration, RestartChainsKeyframesAtTheSharedSample) {
  const std::vector<Sample> samples = helix_samples(400.0, 1.0);
  auto pre = ImuPreintegration::create({});
  ASSERT_TRUE(pre.has_value());
  NavState s = Helix::state(0.0);
  for (std::size_t k = 0; k < samples.size(); ++k) {
    ASSERT_TRUE(pre->integrate(samples[k].t, samples[k].accel, samples[k].gyro).has_value());
    if (k % 100 == 0 && k > 0) {  // a keyframe every 0.25 s
      s = predict_nav_state(s, pre->deltas(), kGravity);
      pre->restart({});
      EXPECT_EQ(pre->t_start_s(), samples[k].t);
    }
  }
  const NavState truth = Helix::state(1.0);
  EXPECT_LT(angle_between(s.R, truth.R), 1e-6);
  EXPECT_LT((s.p - truth.p).norm(), 5e-6);
}

TEST(ImuPreintegration, IntegrateDoesNotAllocate) {
  const std::vector<Sample> samples = helix_samples(400.0, 0.5);
  auto pre = ImuPreintegration::create({});
  ASSERT_TRUE(pre.has_value());
  bool ok = true;
  const testing::AllocationCounter counter;
  for (const Sample& s : samples) ok = pre->integrate(s.t, s.accel, s.gyro).has_value() && ok;
  const std::size_t allocations = counter.count();
  EXPECT_TRUE(ok);
  EXPECT_EQ(allocations, 0u);
}

}  // namespace
}  // namespace apace

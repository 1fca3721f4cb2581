// The VO's sliding-window bundle adjustment on synthetic windows: exact observations of a
// perturbed window are recovered to 1 mm and 0.1 deg (the oldest pose is the gauge), a wrong
// match does not pull the solution (Huber), the window drops its oldest keyframe and the
// landmarks only it saw, and the same window gives the same bits. Marginalizing: a sequence
// longer than the window is recovered exactly in the prior's gauge, deterministically, and
// against fixed-lag on noisy observations (numbers in the test). The newest pose's covariance:
// positive definite, shrinking with more landmarks, matching a Monte-Carlo spread, proper in
// the prior's gauge too.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "apace/vio/sliding_window_ba.hpp"

namespace apace {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;
const StereoIntrinsics kCam{343.2, 442.1, 319.5, 239.5, 0.05};

// Camera looking along +x (optical z) from (x, 0, 1.5), sliding along +y.
Eigen::Isometry3d camera_pose(int k) {
  Eigen::Matrix3d R;
  R << 0, 0, 1, -1, 0, 0, 0, -1, 0;  // columns: camera x, y, z in the world
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R * Eigen::AngleAxisd(0.03 * k, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.1 * k, 0.25 * k, 1.5 + 0.02 * k);
  return T;
}

struct Window {
  std::vector<Eigen::Isometry3d> poses;
  std::unordered_map<std::int64_t, Eigen::Vector3d> points;
  std::vector<std::vector<BaObservation>> observations;
};

// `points` landmarks spread over y in [-2, y_max]; the first ones are the same for any count.
Window make_window(int keyframes, std::uint32_t seed, int points = 150, double y_max = 4.0) {
  Window w;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> y(-2.0, y_max), z(0.3, 2.7), x(3.0, 6.0);
  for (std::int64_t id = 0; id < points; ++id) w.points[id] = Eigen::Vector3d(x(rng), y(rng), z(rng));
  for (int k = 0; k < keyframes; ++k) {
    w.poses.push_back(camera_pose(k));
    std::vector<BaObservation> obs;
    const Eigen::Isometry3d T_cw = w.poses.back().inverse();
    for (std::int64_t id = 0; id < points; ++id) {
      const Eigen::Vector3d pc = T_cw * w.points[id];
      const double u = kCam.fx * pc.x() / pc.z() + kCam.cx, v = kCam.fy * pc.y() / pc.z() + kCam.cy;
      if (pc.z() < 0.5 || u < 0 || v < 0 || u > 639 || v > 479) continue;
      BaObservation o;
      o.landmark_id = id;
      o.uv_left = {u, v};
      if ((id + k) % 3 == 0) o.u_right = kCam.fx * (pc.x() - kCam.baseline_m) / pc.z() + kCam.cx;
      obs.push_back(o);
    }
    w.observations.push_back(obs);
  }
  return w;
}

Eigen::Isometry3d perturb(const Eigen::Isometry3d& T, std::mt19937* rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Isometry3d P = T;
  P.translation() += 0.03 * Eigen::Vector3d(n(*rng), n(*rng), n(*rng));
  const Eigen::Vector3d w = 0.01 * Eigen::Vector3d(n(*rng), n(*rng), n(*rng));
  P.linear() = T.linear() * Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  return P;
}

// The landmarks 4 cm off per axis (1 sigma): the back end's first estimates.
std::unordered_map<std::int64_t, Eigen::Vector3d> initial_landmarks(const Window& w, std::mt19937* rng) {
  std::normal_distribution<double> n(0.0, 0.04);
  std::unordered_map<std::int64_t, Eigen::Vector3d> init;
  for (const auto& [id, p] : w.points) init[id] = p + Eigen::Vector3d(n(*rng), n(*rng), n(*rng));
  return init;
}

SlidingWindowBa fill(const Window& w, std::uint32_t seed, BaConfig config = {}) {
  config.max_iterations = 30;
  auto ba = SlidingWindowBa::create(config, kCam);
  EXPECT_TRUE(ba.has_value());
  std::mt19937 rng(seed);
  const std::unordered_map<std::int64_t, Eigen::Vector3d> noisy = initial_landmarks(w, &rng);
  for (std::size_t k = 0; k < w.poses.size(); ++k) {
    ba->add_keyframe(static_cast<std::int64_t>(k), k == 0 ? w.poses[0] : perturb(w.poses[k], &rng), w.observations[k], noisy);
  }
  return std::move(*ba);
}

void expect_recovered(const SlidingWindowBa& ba, const Window& w, double tol_m, double tol_deg) {
  for (std::size_t k = 0; k < w.poses.size(); ++k) {
    Eigen::Isometry3d T;
    ASSERT_TRUE(ba.keyframe_pose(static_cast<std::int64_t>(k), &T));
    EXPECT_LT((T.translation() - w.poses[k].translation()).norm(), tol_m) << "keyframe " << k;
    EXPECT_LT(Eigen::AngleAxisd(T.linear().transpose() * w.poses[k].linear()).angle() * kRadToDeg, tol_deg) << "keyframe " << k;
  }
}

TEST(SlidingWindowBa, RecoversAPerturbedWindowFromExactObservations) {
  const Window w = make_window(6, 1);
  SlidingWindowBa ba = fill(w, 2);
  const BaSummary s = ba.solve();
  EXPECT_TRUE(s.usable);
  EXPECT_EQ(s.keyframes, 6);
  EXPECT_GT(s.landmarks, 100);
  EXPECT_LT(s.final_cost, 1e-6 * s.initial_cost);
  expect_recovered(ba, w, 1e-3, 0.1);
  int checked = 0;
  for (const auto& [id, p] : ba.landmarks()) {
    EXPECT_LT((p - w.points.at(id)).norm(), 1e-3) << "landmark " << id;
    ++checked;
  }
  EXPECT_GT(checked, 100);
}

double max_translation_error(const SlidingWindowBa& ba, const Window& w) {
  double e = 0;
  for (std::size_t k = 0; k < w.poses.size(); ++k) {
    Eigen::Isometry3d T;
    if (ba.keyframe_pose(static_cast<std::int64_t>(k), &T)) e = std::max(e, (T.translation() - w.poses[k].translation()).norm());
  }
  return e;
}

// Three wrong matches (a grid cell off) in every keyframe but the first: the Huber cost keeps
// the window within 2 cm, and plain least squares is pulled more than 3 times as far.
TEST(SlidingWindowBa, WrongMatchesPullLittleUnderTheRobustCost) {
  Window w = make_window(6, 3);
  for (std::size_t k = 1; k < 6; ++k)
    for (std::size_t i : {5u, 17u, 29u}) w.observations[k][i].uv_left += Eigen::Vector2d(40.0, -25.0);
  SlidingWindowBa robust = fill(w, 4);
  BaConfig quadratic;
  quadratic.huber_px = 1e9;
  SlidingWindowBa plain = fill(w, 4, quadratic);
  EXPECT_TRUE(robust.solve().usable);
  EXPECT_TRUE(plain.solve().usable);
  const double e_robust = max_translation_error(robust, w), e_plain = max_translation_error(plain, w);
  EXPECT_LT(e_robust, 0.02);
  EXPECT_GT(e_plain, 3.0 * e_robust) << "robust " << e_robust << " m, plain " << e_plain << " m";
}

TEST(SlidingWindowBa, DropsTheOldestKeyframeAndWhatOnlyItSaw) {
  const Window w = make_window(6, 5);
  BaConfig c;
  c.window_keyframes = 4;
  SlidingWindowBa ba = fill(w, 6, c);
  EXPECT_EQ(ba.keyframes(), 4);
  Eigen::Isometry3d T;
  EXPECT_FALSE(ba.keyframe_pose(1, &T));
  EXPECT_TRUE(ba.keyframe_pose(2, &T));
  std::unordered_map<std::int64_t, bool> seen;
  for (std::size_t k = 2; k < 6; ++k)
    for (const BaObservation& o : w.observations[k]) seen[o.landmark_id] = true;
  for (const auto& [id, p] : ba.landmarks()) EXPECT_TRUE(seen.count(id)) << "landmark " << id;
  EXPECT_EQ(ba.landmarks().size(), seen.size());
  EXPECT_TRUE(ba.solve().usable);
  Eigen::Isometry3d after, last;
  EXPECT_TRUE(ba.keyframe_pose(2, &after));  // keyframe 2 is the gauge now: it must not move
  EXPECT_EQ(after.matrix(), T.matrix());
  ASSERT_TRUE(ba.keyframe_pose(5, &last));
  // The window is exact relative to its (perturbed) gauge.
  const Eigen::Isometry3d rel = after.inverse() * last, rel_true = w.poses[2].inverse() * w.poses[5];
  EXPECT_LT((rel.translation() - rel_true.translation()).norm(), 1e-3);
}

TEST(SlidingWindowBa, TheGaugeStaysAndTheSameWindowGivesTheSameBits) {
  const Window w = make_window(5, 7);
  SlidingWindowBa a = fill(w, 8), b = fill(w, 8);
  a.solve();
  b.solve();
  Eigen::Isometry3d T0;
  ASSERT_TRUE(a.keyframe_pose(0, &T0));
  EXPECT_LT((T0.matrix() - w.poses[0].matrix()).norm(), 1e-12);
  for (std::int64_t k = 0; k < 5; ++k) {
    Eigen::Isometry3d Ta, Tb;
    ASSERT_TRUE(a.keyframe_pose(k, &Ta) && b.keyframe_pose(k, &Tb));
    EXPECT_EQ(Ta.matrix(), Tb.matrix());
  }
}

TEST(SlidingWindowBa, BadConfigurationIsAnError) {
  BaConfig c;
  c.window_keyframes = 1;
  EXPECT_FALSE(SlidingWindowBa::create(c, kCam).has_value());
  c = BaConfig{};
  c.huber_px = 0;
  EXPECT_FALSE(SlidingWindowBa::create(c, kCam).has_value());
  c = BaConfig{};
  c.max_prior_landmarks = 2;
  EXPECT_FALSE(SlidingWindowBa::create(c, kCam).has_value());
  StereoIntrinsics k = kCam;
  k.baseline_m = 0;
  EXPECT_FALSE(SlidingWindowBa::create(BaConfig{}, k).has_value());
  auto ba = SlidingWindowBa::create(BaConfig{}, kCam);
  ASSERT_TRUE(ba.has_value());
  EXPECT_FALSE(ba->solve().usable);  // an empty window: nothing to solve, not a crash
}

// --- Marginalization ---------------------------------------------------------------------

std::vector<BaObservation> noisy(const std::vector<BaObservation>& obs, double sigma_px, std::mt19937* rng) {
  std::normal_distribution<double> n(0.0, sigma_px);
  std::vector<BaObservation> out = obs;
  for (BaObservation& o : out) {
    o.uv_left += Eigen::Vector2d(n(*rng), n(*rng));
    if (std::isfinite(o.u_right)) o.u_right += n(*rng);
  }
  return out;
}

struct PoseError {
  double m = 0, deg = 0;
};

PoseError pose_error(const SlidingWindowBa& ba, std::int64_t k, const Eigen::Isometry3d& truth) {
  Eigen::Isometry3d T;
  if (!ba.keyframe_pose(k, &T)) return {1e9, 1e9};
  return {(T.translation() - truth.translation()).norm(),
          Eigen::AngleAxisd(T.linear().transpose() * truth.linear()).angle() * kRadToDeg};
}

// Keyframes added one at a time as the back end does (perturbed pose inits, landmark inits
// 4 cm off, observations with sigma_px noise), a solve after each; the newest pose's error
// after each solve.
std::vector<PoseError> run_sequence(const Window& w, const BaConfig& config, std::uint32_t seed, double sigma_px,
                                    SlidingWindowBa* out = nullptr, std::vector<BaSummary>* summaries = nullptr) {
  auto ba = SlidingWindowBa::create(config, kCam);
  EXPECT_TRUE(ba.has_value());
  std::mt19937 rng(seed);
  const std::unordered_map<std::int64_t, Eigen::Vector3d> init = initial_landmarks(w, &rng);
  std::vector<PoseError> errors;
  for (std::size_t k = 0; k < w.poses.size(); ++k) {
    const auto obs = sigma_px > 0 ? noisy(w.observations[k], sigma_px, &rng) : w.observations[k];
    ba->add_keyframe(static_cast<std::int64_t>(k), k == 0 ? w.poses[0] : perturb(w.poses[k], &rng), obs, init);
    const BaSummary s = ba->solve();
    EXPECT_TRUE(k == 0 || s.usable) << "keyframe " << k;
    if (summaries) summaries->push_back(s);
    errors.push_back(pose_error(*ba, static_cast<std::int64_t>(k), w.poses[k]));
  }
  if (out) *out = std::move(*ba);
  return errors;
}

BaConfig sliding(int window, bool marginalize) {
  BaConfig c;
  c.window_keyframes = window;
  c.max_iterations = 30;
  c.marginalize = marginalize;
  return c;
}

// Twelve keyframes through a window of four: the prior (from the first keyframe, the gauge)
// carries the world frame, and every newest pose and the last window are exact.
TEST(SlidingWindowBa, MarginalizingALongerSequenceRecoversTheTruth) {
  const Window w = make_window(12, 9, 200, 5.5);
  SlidingWindowBa ba = *SlidingWindowBa::create(BaConfig{}, kCam);
  const std::vector<PoseError> errors = run_sequence(w, sliding(4, true), 10, 0.0, &ba);
  EXPECT_TRUE(ba.has_prior());
  EXPECT_EQ(ba.keyframes(), 4);
  for (std::size_t k = 0; k < errors.size(); ++k) {
    EXPECT_LT(errors[k].m, 1e-3) << "keyframe " << k;
    EXPECT_LT(errors[k].deg, 0.1) << "keyframe " << k;
  }
  for (std::int64_t k = 8; k < 12; ++k) {
    const PoseError e = pose_error(ba, k, w.poses[k]);
    EXPECT_LT(e.m, 1e-3) << "keyframe " << k;
    EXPECT_LT(e.deg, 0.1) << "keyframe " << k;
  }
  int checked = 0;
  for (const auto& [id, p] : ba.landmarks()) {
    Eigen::Vector3d x;
    ASSERT_TRUE(ba.landmark(id, &x));
    EXPECT_LT((x - w.points.at(id)).norm(), 1e-3) << "landmark " << id;
    ++checked;
  }
  EXPECT_GT(checked, 50);
}

TEST(SlidingWindowBa, MarginalizedSolvesGiveTheSameBits) {
  const Window w = make_window(9, 13, 200, 5.0);
  SlidingWindowBa a = *SlidingWindowBa::create(BaConfig{}, kCam), b = a;
  std::vector<BaSummary> sa, sb;
  run_sequence(w, sliding(4, true), 14, 1.0, &a, &sa);
  run_sequence(w, sliding(4, true), 14, 1.0, &b, &sb);
  ASSERT_TRUE(a.has_prior() && b.has_prior());
  for (std::int64_t k = 5; k < 9; ++k) {
    Eigen::Isometry3d Ta, Tb;
    ASSERT_TRUE(a.keyframe_pose(k, &Ta) && b.keyframe_pose(k, &Tb));
    EXPECT_EQ(Ta.matrix(), Tb.matrix()) << "keyframe " << k;
  }
  for (const auto& [id, p] : a.landmarks()) EXPECT_EQ(p, b.landmarks().at(id)) << "landmark " << id;
  ASSERT_EQ(sa.size(), sb.size());
  for (std::size_t k = 0; k < sa.size(); ++k) {
    EXPECT_EQ(sa[k].final_cost, sb[k].final_cost);
    EXPECT_EQ(sa[k].newest_pose_covariance, sb[k].newest_pose_covariance);
  }
}

// Noisy observations (1 px) through a window of four, four seeds: the RMS error of the newest
// pose, marginalizing and fixed-lag. Measured (seeds 1-4 / 5-8 / 9-12), fixed-lag against
// marginalized: rotation 0.181 / 0.247 / 0.190 deg against 0.136 / 0.182 / 0.130 deg,
// translation 0.036 / 0.025 / 0.048 m against 0.049 / 0.041 / 0.045 m. The rotation is better
// by a quarter every time; the translation drifts more in scale (the prior is linearized at
// landmark depths this 5 cm baseline leaves uncertain, sliding_window_ba.hpp), so it only gets
// a bound above the worst ratio seen (1.64).
TEST(SlidingWindowBa, MarginalizationAgainstFixedLagOnNoisyObservations) {
  const Window w = make_window(14, 21, 200, 6.0);
  double sq[2][2] = {{0, 0}, {0, 0}};  // [fixed, marginalized][m, deg]
  int n = 0;
  for (std::uint32_t seed = 1; seed <= 4; ++seed) {
    for (int marg = 0; marg < 2; ++marg) {
      const std::vector<PoseError> e = run_sequence(w, sliding(4, marg == 1), seed, 1.0);
      for (std::size_t k = 4; k < e.size(); ++k) {
        sq[marg][0] += e[k].m * e[k].m;
        sq[marg][1] += e[k].deg * e[k].deg;
        n += marg;
      }
    }
  }
  const double fixed_m = std::sqrt(sq[0][0] / n), fixed_deg = std::sqrt(sq[0][1] / n);
  const double marg_m = std::sqrt(sq[1][0] / n), marg_deg = std::sqrt(sq[1][1] / n);
  std::printf("newest pose RMS over 4 seeds: fixed-lag %.4f m %.3f deg, marginalized %.4f m %.3f deg\n", fixed_m, fixed_deg,
              marg_m, marg_deg);
  EXPECT_LT(marg_deg, fixed_deg);
  EXPECT_LT(marg_m, 2.0 * fixed_m);
}

// --- Covariance of the newest pose -------------------------------------------------------

BaConfig quadratic() {
  BaConfig c;
  c.huber_px = 1e6;  // least squares: the covariance is exact to first order
  return c;
}

using Matrix6d = Eigen::Matrix<double, 6, 6>;

double min_eigenvalue(const Matrix6d& C) { return Eigen::SelfAdjointEigenSolver<Matrix6d>(C).eigenvalues().minCoeff(); }

bool positive_definite(const Matrix6d& C) { return (C - C.transpose()).norm() == 0.0 && min_eigenvalue(C) > 0; }

// Twice the landmarks (the first 150 the same): the covariance shrinks in every direction.
TEST(SlidingWindowBa, NewestPoseCovarianceIsPositiveDefiniteAndShrinksWithMoreLandmarks) {
  SlidingWindowBa few = fill(make_window(6, 31), 32), many = fill(make_window(6, 31, 300), 32);
  const BaSummary a = few.solve(), b = many.solve();
  ASSERT_TRUE(a.has_covariance && b.has_covariance);
  EXPECT_TRUE(positive_definite(a.newest_pose_covariance));
  EXPECT_TRUE(positive_definite(b.newest_pose_covariance));
  EXPECT_GT(min_eigenvalue(a.newest_pose_covariance - b.newest_pose_covariance), -1e-9 * a.newest_pose_covariance.norm());
  EXPECT_LT(b.newest_pose_covariance.trace(), 0.8 * a.newest_pose_covariance.trace());
  for (int i = 0; i < 6; ++i) EXPECT_LT(b.newest_pose_covariance(i, i), a.newest_pose_covariance(i, i)) << "axis " << i;
}

// (camera centre, rotation about the world axes) of the truth relative to the estimate.
Eigen::Matrix<double, 6, 1> world_error(const Eigen::Isometry3d& estimate, const Eigen::Isometry3d& truth) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = truth.translation() - estimate.translation();
  const Eigen::AngleAxisd d(truth.linear() * estimate.linear().transpose());
  e.tail<3>() = d.angle() * d.axis();
  return e;
}

// 200 windows with 1 px noise: the spread of the newest pose's error against the covariance
// the solves report. With 200 trials a variance is known to ~10 % (1 sigma), so each diagonal
// ratio must lie in [0.6, 1.6] (4 sigma), and the mean normalized squared error (chi^2, 6
// degrees of freedom, 1 sigma of the mean 0.25) in [5, 7].
TEST(SlidingWindowBa, NewestPoseCovarianceAgreesWithMonteCarlo) {
  const Window w = make_window(6, 41);
  constexpr int kTrials = 200;
  std::vector<Eigen::Matrix<double, 6, 1>> errors;
  Matrix6d predicted = Matrix6d::Zero();
  double nees = 0;
  for (int t = 0; t < kTrials; ++t) {
    Window noisy_window = w;
    std::mt19937 rng(1000 + t);
    for (auto& obs : noisy_window.observations) obs = noisy(obs, 1.0, &rng);
    SlidingWindowBa ba = fill(noisy_window, 2000 + t, quadratic());
    const BaSummary s = ba.solve();
    ASSERT_TRUE(s.usable && s.has_covariance) << "trial " << t;
    Eigen::Isometry3d T;
    ASSERT_TRUE(ba.keyframe_pose(5, &T));
    errors.push_back(world_error(T, w.poses[5]));
    predicted += s.newest_pose_covariance / kTrials;
    nees += errors.back().dot(s.newest_pose_covariance.ldlt().solve(errors.back())) / kTrials;
  }
  Eigen::Matrix<double, 6, 1> mean = Eigen::Matrix<double, 6, 1>::Zero();
  for (const auto& e : errors) mean += e / kTrials;
  Matrix6d empirical = Matrix6d::Zero();
  for (const auto& e : errors) empirical += (e - mean) * (e - mean).transpose() / (kTrials - 1);
  for (int i = 0; i < 6; ++i) {
    const double ratio = empirical(i, i) / predicted(i, i);
    std::printf("axis %d: predicted sigma %.3g, empirical %.3g (variance ratio %.2f)\n", i, std::sqrt(predicted(i, i)),
                std::sqrt(empirical(i, i)), ratio);
    EXPECT_GT(ratio, 0.6) << "axis " << i;
    EXPECT_LT(ratio, 1.6) << "axis " << i;
  }
  std::printf("mean normalized squared error %.2f (6 expected)\n", nees);
  EXPECT_GT(nees, 5.0);
  EXPECT_LT(nees, 7.0);
}

TEST(SlidingWindowBa, CovarianceOnlyWhenAskedAndSolved) {
  BaConfig off;
  off.covariance = false;
  SlidingWindowBa ba = fill(make_window(4, 51), 52, off);
  const BaSummary s = ba.solve();
  EXPECT_TRUE(s.usable);
  EXPECT_FALSE(s.has_covariance);
  EXPECT_EQ(s.newest_pose_covariance, Matrix6d::Zero());
  auto empty = SlidingWindowBa::create(BaConfig{}, kCam);
  ASSERT_TRUE(empty.has_value());
  EXPECT_FALSE(empty->solve().has_covariance);
}

// In the prior's gauge the newest pose still has a proper covariance, of the same order as
// the fixed-lag one on the same data.
TEST(SlidingWindowBa, CovarianceWithAMarginalizationPrior) {
  const Window w = make_window(9, 61, 200, 5.0);
  std::vector<BaSummary> marg, fixed;
  run_sequence(w, sliding(4, true), 62, 1.0, nullptr, &marg);
  run_sequence(w, sliding(4, false), 62, 1.0, nullptr, &fixed);
  for (std::size_t k = 1; k < marg.size(); ++k) {
    ASSERT_TRUE(marg[k].has_covariance && fixed[k].has_covariance) << "keyframe " << k;
    EXPECT_TRUE(positive_definite(marg[k].newest_pose_covariance)) << "keyframe " << k;
    const double ratio = marg[k].newest_pose_covariance.trace() / fixed[k].newest_pose_covariance.trace();
    EXPECT_GT(ratio, 0.1) << "keyframe " << k;
    EXPECT_LT(ratio, 10.0) << "keyframe " << k;
  }
}

}  // namespace
}  // namespace apace

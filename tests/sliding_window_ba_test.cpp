// The VO's sliding-window bundle adjustment on synthetic windows: exact observations of a
// perturbed window are recovered to 1 mm and 0.1 deg (the oldest pose is the gauge), a wrong
// match does not pull the solution (Huber), the window drops its oldest keyframe and the
// landmarks only it saw, and the same window gives the same bits.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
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

Window make_window(int keyframes, std::uint32_t seed) {
  Window w;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> y(-2.0, 4.0), z(0.3, 2.7), x(3.0, 6.0);
  for (std::int64_t id = 0; id < 150; ++id) w.points[id] = Eigen::Vector3d(x(rng), y(rng), z(rng));
  for (int k = 0; k < keyframes; ++k) {
    w.poses.push_back(camera_pose(k));
    std::vector<BaObservation> obs;
    const Eigen::Isometry3d T_cw = w.poses.back().inverse();
    for (std::int64_t id = 0; id < 150; ++id) {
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

SlidingWindowBa fill(const Window& w, std::uint32_t seed, BaConfig config = {}) {
  config.max_iterations = 30;
  auto ba = SlidingWindowBa::create(config, kCam);
  EXPECT_TRUE(ba.has_value());
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 0.04);
  std::unordered_map<std::int64_t, Eigen::Vector3d> noisy;
  for (const auto& [id, p] : w.points) noisy[id] = p + Eigen::Vector3d(n(rng), n(rng), n(rng));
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
  StereoIntrinsics k = kCam;
  k.baseline_m = 0;
  EXPECT_FALSE(SlidingWindowBa::create(BaConfig{}, k).has_value());
  auto ba = SlidingWindowBa::create(BaConfig{}, kCam);
  ASSERT_TRUE(ba.has_value());
  EXPECT_FALSE(ba->solve().usable);  // an empty window: nothing to solve, not a crash
}

}  // namespace
}  // namespace apace

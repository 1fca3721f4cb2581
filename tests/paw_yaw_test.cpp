// PAW baseline yaw optimizer: the smooth frustum indicator (values and yaw derivative), the
// cost gradient against finite differences, turning towards landmarks off to one side, and
// the yaw-rate limit after optimization.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "apace/core/rng.hpp"
#include "apace/yaw/paw_yaw.hpp"
#include "support/gradient_check.hpp"

namespace apace {
namespace {

using testing::max_gradient_error;
using testing::numeric_gradient;

constexpr double kPi = M_PI;

// Constant-velocity straight flight along +x at height 1.5 m: n control points, knot span dt.
PositionSpline straight_flight(int n, double dt, double speed) {
  PositionSpline::ControlPoints q(3, n);
  for (int i = 0; i < n; ++i) q.col(i) = Eigen::Vector3d(speed * dt * (i - 1), 0.0, 1.5);
  return PositionSpline(q, dt);
}

// A weaving, climbing flight: non-zero accelerations tilt the thrust axis.
PositionSpline curved_flight(int n, double dt) {
  PositionSpline::ControlPoints q(3, n);
  for (int i = 0; i < n; ++i) {
    const double s = i * dt;
    q.col(i) = Eigen::Vector3d(1.5 * s, 1.2 * std::sin(0.9 * s), 1.5 + 0.4 * std::sin(0.5 * s));
  }
  return PositionSpline(q, dt);
}

TEST(PawVisibility, SmoothIndicatorMatchesTheFrustum) {
  const PawFovModel fov;  // 86 x 57 deg, 5 m
  const Eigen::Vector3d p(0.0, 0.0, 1.0);
  const Eigen::Vector3d hover = Eigen::Vector3d::Zero();
  const auto vis = [&](const Eigen::Vector3d& f, double yaw) { return paw_visibility(p, hover, yaw, f, fov); };
  EXPECT_GT(vis(Eigen::Vector3d(2.0, 0.0, 1.0), 0.0), 0.999);               // straight ahead
  EXPECT_GT(vis(Eigen::Vector3d(0.0, 2.0, 1.0), kPi / 2), 0.999);           // ahead after yawing left
  EXPECT_GT(vis(Eigen::Vector3d(3.0, 1.0, 1.2), 0.0), 0.99);                // well inside
  EXPECT_LT(vis(Eigen::Vector3d(-2.0, 0.0, 1.0), 0.0), 1e-8);               // behind
  EXPECT_LT(vis(Eigen::Vector3d(0.0, 2.0, 1.0), 0.0), 1e-3);                // 90 deg left
  EXPECT_LT(vis(Eigen::Vector3d(1.0, std::tan(1.05), 1.0), 0.0), 0.01);     // 60 deg left: outside 43
  EXPECT_LT(vis(Eigen::Vector3d(1.0, -std::tan(1.05), 1.0), 0.0), 0.01);    // 60 deg right
  EXPECT_LT(vis(Eigen::Vector3d(2.0, 0.0, 3.0), 0.0), 0.01);                // 45 deg up: outside 28.5
  EXPECT_LT(vis(Eigen::Vector3d(2.0, 0.0, -1.0), 0.0), 0.01);               // 45 deg down
  EXPECT_LT(vis(Eigen::Vector3d(8.0, 0.0, 1.0), 0.0), 1e-4);                // beyond 5 m depth
  EXPECT_NEAR(vis(Eigen::Vector3d(5.0, 0.0, 1.0), 0.0), 0.5, 0.01);         // at the depth limit
  const double h = 0.5 * fov.hfov_rad;
  EXPECT_NEAR(vis(Eigen::Vector3d(2.0 * std::cos(h), 2.0 * std::sin(h), 1.0), 0.0), 0.5, 0.01);  // left edge
  EXPECT_EQ(vis(p, 0.0), 0.0);  // at the camera: invisible, not NaN

  // Forward acceleration pitches the camera down; a landmark ahead and below stays visible,
  // one ahead and far above leaves the view.
  const Eigen::Vector3d accel(4.0, 0.0, 0.0);
  EXPECT_GT(paw_visibility(p, accel, 0.0, Eigen::Vector3d(3.0, 0.0, 0.2), fov), 0.9);
  EXPECT_LT(paw_visibility(p, accel, 0.0, Eigen::Vector3d(2.0, 0.0, 2.9), fov), 0.01);
}

TEST(PawVisibility, YawDerivativeMatchesFiniteDifferences) {
  Rng rng(11);
  const PawFovModel fov;
  double worst = 0.0;
  int significant = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const Eigen::Vector3d p(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(0.5, 2));
    const Eigen::Vector3d acc(rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-2, 2));
    const Eigen::Vector3d f = p + Eigen::Vector3d(rng.uniform(-6, 6), rng.uniform(-6, 6), rng.uniform(-3, 3));
    const double yaw = rng.uniform(-4, 4);
    double d = 0.0;
    paw_visibility(p, acc, yaw, f, fov, &d);
    const double eps = 1e-6;
    const double num = (paw_visibility(p, acc, yaw + eps, f, fov) - paw_visibility(p, acc, yaw - eps, f, fov)) / (2 * eps);
    worst = std::max(worst, std::abs(d - num) / std::max(1e-3, std::abs(num)));
    if (std::abs(num) > 0.1) ++significant;
  }
  EXPECT_LT(worst, 1e-5);
  EXPECT_GT(significant, 100);  // the check saw real slopes, not just flat zeros
}

// Fewer evaluations than the default 200, so the sanitizer build stays quick.
PawYawConfig small_config() {
  PawYawConfig cfg;
  cfg.budget.max_evaluations = 100;
  return cfg;
}

TEST(PawYawOptimizer, CostGradientMatchesFiniteDifferences) {
  Rng rng(5);
  const PositionSpline pos = curved_flight(20, 0.25);
  std::vector<Eigen::Vector3d> landmarks;
  for (int i = 0; i < 80; ++i) {
    landmarks.emplace_back(rng.uniform(-1, 8), rng.uniform(-4, 4), rng.uniform(0, 3));
  }
  PawYawConfig cfg = small_config();
  cfg.w_rate = 50.0;  // comparable to the other terms, so its gradient is checked too
  PawYawOptimizer opt;
  ASSERT_TRUE(opt.configure(32, cfg));
  const PawYawProblem problem{&pos, landmarks, 0.3, 0.2, 1.0};
  ASSERT_TRUE(opt.set_problem(problem));
  ASSERT_EQ(opt.num_control_points(), 20);
  EXPECT_EQ(opt.num_frames(), static_cast<int>(std::floor(17 * 0.25 * 20 + 1e-9)) + 1);

  for (int trial = 0; trial < 2; ++trial) {
    std::vector<double> xi(opt.initial_guess().begin(), opt.initial_guess().end());
    for (double& v : xi) v += rng.uniform(-0.6, 0.6);  // rate excess in places
    std::vector<double> g(xi.size());
    const double f0 = opt.cost(xi, g);
    EXPECT_TRUE(std::isfinite(f0));
    const auto num = numeric_gradient([&](const std::vector<double>& x) { return opt.cost(x, {}); }, xi, 1e-6);
    double scale = 1e-6;
    for (double v : num) scale = std::max(scale, 1e-4 * std::abs(v));
    EXPECT_LT(max_gradient_error(g, num, scale), 1e-4) << "trial " << trial;

    std::vector<double> gc(xi.size());
    const double c = opt.covisibility(xi, gc);
    EXPECT_GT(c, 1.0);  // the check is not trivially on zeros
    const auto numc = numeric_gradient([&](const std::vector<double>& x) { return opt.covisibility(x, {}); }, xi, 1e-6);
    double cscale = 1e-6;
    for (double v : numc) cscale = std::max(cscale, 1e-4 * std::abs(v));
    EXPECT_LT(max_gradient_error(gc, numc, cscale), 1e-4) << "trial " << trial;
  }
}

double max_sampled_rate(const YawSpline& yaw) {
  double worst = 0.0;
  for (double t = 0.0; t <= yaw.duration(); t += 0.005) worst = std::max(worst, std::abs(yaw.velocity(t)[0]));
  return worst;
}

// Straight flight at 2 m/s along +x past a cluster of landmarks 3-5 m to the left (+y) at
// x = 11..13: looking along the velocity the cluster is outside the 86 deg view while it is
// within the 5 m depth.
struct ClusterScene {
  PositionSpline pos = straight_flight(53, 0.2, 2.0);  // 10 s, 0 -> 20 m
  std::vector<Eigen::Vector3d> landmarks;
  ClusterScene() {
    Rng rng(1);
    for (int i = 0; i < 60; ++i) {
      landmarks.emplace_back(12 + rng.uniform(-1, 1), 4 + rng.uniform(-1, 1), 1.5 + rng.uniform(-1, 1));
    }
  }
};

TEST(PawYawOptimizer, TurnsTowardsALandmarkClusterOffToOneSide) {
  const ClusterScene scene;
  PawYawOptimizer opt;
  ASSERT_TRUE(opt.configure(60, small_config()));
  const PawYawProblem problem{&scene.pos, scene.landmarks, 0.0, 0.0, 1.57};
  YawSpline yaw;
  auto r = opt.optimize(problem, &yaw);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->frames, 201);
  EXPECT_EQ(r->landmarks, 60);
  ASSERT_EQ(yaw.num_control_points(), 53);
  EXPECT_DOUBLE_EQ(yaw.dt(), 0.2);

  // The initial guess is the velocity direction (yaw 0), and its covisibility is what the
  // result reports as the baseline.
  for (double v : opt.initial_guess()) EXPECT_NEAR(v, 0.0, 1e-12);
  std::vector<double> init(opt.initial_guess().begin(), opt.initial_guess().end());
  EXPECT_NEAR(opt.covisibility(init, {}), r->initial_covisibility, 1e-9);
  EXPECT_LT(r->initial_covisibility, 100.0);
  EXPECT_GT(r->final_covisibility, 10.0 * r->initial_covisibility);
  EXPECT_LT(r->minimizer.best_cost, r->minimizer.initial_cost);

  // Approaching and passing the cluster (x = 8 .. 14 m, t = 4 .. 7 s) the camera looks left.
  double mean = 0.0;
  int count = 0;
  for (double t = 4.0; t <= 7.0; t += 0.1, ++count) mean += yaw.position(t)[0];
  mean /= count;
  EXPECT_GT(mean, 0.6);
  std::printf("covisibility %.1f -> %.1f, mean yaw near the cluster %.2f rad, %d evaluations\n",
              r->initial_covisibility, r->final_covisibility, mean, r->minimizer.evaluations);
  // The camera really sees the cluster there: most of it inside the view at t = 5.5 s.
  int seen = 0;
  const Eigen::Vector3d p = scene.pos.position(5.5);
  for (const auto& f : scene.landmarks) {
    seen += paw_visibility(p, scene.pos.acceleration(5.5), yaw.position(5.5)[0], f, PawFovModel{}) > 0.5;
  }
  EXPECT_GT(seen, 20);
  // The start state holds.
  EXPECT_NEAR(yaw.position(0.0)[0], 0.0, 1e-9);
  EXPECT_NEAR(yaw.velocity(0.0)[0], 0.0, 1e-9);
  EXPECT_LE(max_sampled_rate(yaw), 1.57);
}

TEST(PawYawOptimizer, YawRateWithinTheLimitAfterOptimization) {
  const ClusterScene scene;
  Rng rng(9);
  std::vector<Eigen::Vector3d> cloud = scene.landmarks;
  for (int i = 0; i < 20; ++i) cloud.emplace_back(rng.uniform(-2, 22), rng.uniform(-6, 6), rng.uniform(0, 3));
  int restarted = 0;
  for (const double limit : {1.0, 0.4}) {
    for (const double w_rate : {1e4, 1e2}) {  // a weak penalty relies on the stiffer re-runs
      PawYawConfig cfg = small_config();
      cfg.budget.max_evaluations = 80;
      cfg.camera_rate_hz = 10.0;  // keeps the sanitizer build quick
      cfg.w_rate = w_rate;
      PawYawOptimizer opt;
      ASSERT_TRUE(opt.configure(60, cfg));
      const PawYawProblem problem{&scene.pos, cloud, 0.5, 0.0, limit};
      YawSpline yaw;
      auto r = opt.optimize(problem, &yaw);
      ASSERT_TRUE(r) << r.error().message;
      EXPECT_LE(r->max_rate_ctrl_radps, limit) << "limit " << limit << " w_rate " << w_rate;
      EXPECT_LE(max_sampled_rate(yaw), limit) << "limit " << limit << " w_rate " << w_rate;
      EXPECT_GE(r->final_covisibility, r->initial_covisibility);
      restarted += r->rate_restarts > 0;
      std::printf("limit %.2f w_rate %.0e: restarts %d, evaluations %d, covisibility %.1f -> %.1f\n", limit, w_rate,
                  r->rate_restarts, r->minimizer.evaluations, r->initial_covisibility, r->final_covisibility);
    }
  }
  EXPECT_GT(restarted, 0);  // the weak penalty needed the stiffer re-runs at least once
}

// Every reading moves this clock on by a millisecond: time passes with the work done.
class TickOnRead final : public MonotonicClock {
 public:
  double now_s() const noexcept override { return now += 0.001; }
  mutable double now = 0.0;
};

TEST(PawYawOptimizer, RateRestartsShareOneTimeBudget) {
  const ClusterScene scene;
  Rng rng(9);
  std::vector<Eigen::Vector3d> cloud = scene.landmarks;
  for (int i = 0; i < 20; ++i) cloud.emplace_back(rng.uniform(-2, 22), rng.uniform(-6, 6), rng.uniform(0, 3));
  const PawYawProblem problem{&scene.pos, cloud, 0.5, 0.0, 0.4};
  const auto run = [&](double max_time_s) {
    PawYawConfig cfg = small_config();
    cfg.budget.max_evaluations = 80;
    cfg.budget.max_time_s = max_time_s;
    cfg.camera_rate_hz = 10.0;
    cfg.w_rate = 1e2;  // weak: the stiffer re-runs are needed (see the test above)
    PawYawOptimizer opt;
    EXPECT_TRUE(opt.configure(60, cfg));
    TickOnRead clock;
    opt.set_clock(&clock);
    YawSpline yaw;
    auto r = opt.optimize(problem, &yaw);
    EXPECT_TRUE(r);
    return r ? *r : PawYawResult{};
  };
  const PawYawResult unlimited = run(0.0);
  ASSERT_GT(unlimited.rate_restarts, 0);
  // With a limit the clock is read once per evaluation: these re-runs would take > 0.2 s.
  ASSERT_GT(unlimited.minimizer.evaluations, 200);
  // The first run (80 evaluations) fits in 0.1 s; the re-run gets only what it leaves.
  const PawYawResult limited = run(0.1);
  EXPECT_GE(limited.rate_restarts, 1);
  EXPECT_LE(limited.minimizer.time_s, 0.1 + 0.002);
  EXPECT_LE(limited.minimizer.evaluations, 100);
  EXPECT_EQ(limited.minimizer.reason, StopReason::kTimeBudget);
  std::printf("ticking clock: unlimited %d evaluations over %d re-runs, limited to 0.1 s: %.3f s, %d over %d\n",
              unlimited.minimizer.evaluations, unlimited.rate_restarts, limited.minimizer.time_s,
              limited.minimizer.evaluations, limited.rate_restarts);
}

TEST(PawYawOptimizer, VelocityGuideFollowsTheHeading) {
  PositionSpline::ControlPoints q(3, 30);
  for (int i = 0; i < 30; ++i) q.col(i) = Eigen::Vector3d(1.0, 1.0, 0.0) * 0.3 * (i - 1) + Eigen::Vector3d(0, 0, 1);
  const PositionSpline diagonal(q, 0.2);
  const auto guide = velocity_yaw_guide(diagonal, 3.0, 0.2);
  ASSERT_EQ(guide.size(), 28u);
  EXPECT_EQ(guide[0], 3.0);
  for (size_t k = 1; k < guide.size(); ++k) EXPECT_LE(std::abs(guide[k] - guide[k - 1]), 0.2 + 1e-12);
  EXPECT_NEAR(guide.back(), kPi / 4, 1e-9);  // turned the short way round, rate-limited
  // Unwrapping: starting near +pi and heading to -pi + 0.1 turns through pi, not back round.
  PositionSpline::ControlPoints w(3, 10);
  for (int i = 0; i < 10; ++i) w.col(i) = Eigen::Vector3d(std::cos(-kPi + 0.1), std::sin(-kPi + 0.1), 0.0) * 0.3 * i;
  const auto g2 = velocity_yaw_guide(PositionSpline(w, 0.2), kPi - 0.1, 1.0);
  EXPECT_NEAR(g2.back(), kPi + 0.1, 1e-9);
}

TEST(PawYawOptimizer, RejectsBadInputs) {
  PawYawOptimizer opt;
  const PositionSpline pos = straight_flight(10, 0.2, 1.0);
  const std::vector<Eigen::Vector3d> none;
  YawSpline yaw;
  EXPECT_EQ(opt.optimize({&pos, none, 0.0, 0.0, 1.0}, &yaw).error().code, ErrorCode::kNotConfigured);
  EXPECT_EQ(opt.configure(3, PawYawConfig{}).error().code, ErrorCode::kInvalidArgument);
  PawYawConfig bad;
  bad.fov.hfov_rad = 0.0;
  EXPECT_EQ(opt.configure(20, bad).error().code, ErrorCode::kInvalidArgument);
  bad = PawYawConfig{};
  bad.camera_rate_hz = 0.0;
  EXPECT_EQ(opt.configure(20, bad).error().code, ErrorCode::kInvalidArgument);
  bad = PawYawConfig{};
  bad.w_covis = -1.0;
  EXPECT_EQ(opt.configure(20, bad).error().code, ErrorCode::kInvalidArgument);

  ASSERT_TRUE(opt.configure(8, PawYawConfig{}));
  EXPECT_EQ(opt.optimize({&pos, none, 0.0, 0.0, 1.0}, &yaw).error().code, ErrorCode::kCapacityExceeded);
  ASSERT_TRUE(opt.configure(20, PawYawConfig{}));
  EXPECT_EQ(opt.optimize({nullptr, none, 0.0, 0.0, 1.0}, &yaw).error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(opt.optimize({&pos, none, NAN, 0.0, 1.0}, &yaw).error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(opt.optimize({&pos, none, 0.0, 0.0, 0.0}, &yaw).error().code, ErrorCode::kInvalidArgument);
  const std::vector<Eigen::Vector3d> nan_landmark{Eigen::Vector3d(1.0, NAN, 0.0)};
  EXPECT_EQ(opt.optimize({&pos, nan_landmark, 0.0, 0.0, 1.0}, &yaw).error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(opt.optimize({&pos, none, 0.0, 0.0, 1.0}, nullptr).error().code, ErrorCode::kInvalidArgument);
  // No landmarks: nothing to see, the yaw stays smooth and valid.
  auto r = opt.optimize({&pos, none, 0.0, 0.0, 1.0}, &yaw);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->final_covisibility, 0.0);
  EXPECT_EQ(yaw.num_control_points(), 10);
}

}  // namespace
}  // namespace apace

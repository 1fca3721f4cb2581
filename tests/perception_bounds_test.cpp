// Bounded perception work and occlusion: at fixed K the plan-mean f_vc and f_para of a fixed
// trajectory, and the yaw stages' covisibility, barely move when the feature density is
// scaled x4 (the paper's plain sums grow x4); a wall between a knot and a feature takes the
// feature out of the pair sets, the knot perception and the reported metrics.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "apace/core/rng.hpp"
#include "apace/map/line_of_sight.hpp"
#include "apace/perception_cost/parallax_cost.hpp"
#include "apace/perception_cost/vertical_covisibility_cost.hpp"
#include "apace/planner/knot_perception.hpp"
#include "apace/planner/perception_metrics.hpp"
#include "apace/planner/yaw_covisibility_term.hpp"
#include "support/cost_term_eval.hpp"

namespace apace {
namespace {

using testing::eval_term;

const VisibilityParams kParams = VisibilityParams::from_fov(86.0 * M_PI / 180.0, 57.0 * M_PI / 180.0, 5.0);

// Features uniform on the walls (y = +-0.8), floor and ceiling (z = 0, 3) of a corridor
// along x in [-2, 42], `density` per square metre.
std::vector<Eigen::Vector3d> corridor_features(Rng& rng, double density) {
  std::vector<Eigen::Vector3d> pts;
  const double length = 44.0, width = 1.6, height = 3.0;
  const int walls = static_cast<int>(density * 2.0 * length * height);
  const int flats = static_cast<int>(density * 2.0 * length * width);
  for (int i = 0; i < walls; ++i) {
    const double x = rng.uniform(-2.0, 42.0), z = rng.uniform(0.0, height);
    pts.emplace_back(x, i % 2 == 0 ? -0.8 : 0.8, z);
  }
  for (int i = 0; i < flats; ++i) {
    const double x = rng.uniform(-2.0, 42.0), y = rng.uniform(-0.8, 0.8);
    pts.emplace_back(x, y, i % 2 == 0 ? 0.0 : height);
  }
  return pts;
}

// A weaving, climbing flight down the corridor, 0.5 m per knot span.
Eigen::Matrix3Xd corridor_flight(double phase) {
  const int n = 82;
  Eigen::Matrix3Xd q(3, n);
  for (int i = 0; i < n; ++i) {
    q.col(i) = Eigen::Vector3d(0.5 * i - 0.5, 0.3 * std::sin(0.4 * i + phase), 1.5 + 0.3 * std::sin(0.25 * i + phase));
  }
  return q;
}

// The same surfaces with `factor` times the density: every feature with factor - 1 copies
// moved within its surface by up to 5 cm (the same texture, more features on it), so the
// comparison measures the weighting, not two independent draws of the texture.
std::vector<Eigen::Vector3d> denser(Rng& rng, const std::vector<Eigen::Vector3d>& pts, int factor) {
  std::vector<Eigen::Vector3d> out;
  for (const Eigen::Vector3d& p : pts) {
    out.push_back(p);
    for (int c = 1; c < factor; ++c) {
      Eigen::Vector3d q = p;
      const bool on_wall = std::abs(std::abs(p.y()) - 0.8) < 1e-9;
      q.x() += rng.uniform(-0.05, 0.05);
      (on_wall ? q.z() : q.y()) += rng.uniform(-0.05, 0.05);
      out.push_back(q);
    }
  }
  return out;
}

struct Costs {
  double vc = 0.0, para = 0.0;
};

Costs stage1_costs(const std::vector<Eigen::Vector3d>& pts, FeatureSum sum, int k, const Eigen::Matrix3Xd& q,
                   double dt) {
  const FeatureCloud cloud = *FeatureCloud::build(pts, FeatureCloudConfig{});
  PerceptionCostConfig cfg;
  cfg.sum = sum;
  cfg.max_features_per_pair = k;
  VerticalCovisibilityCost vc;
  ParallaxCost para;
  EXPECT_TRUE(vc.configure(&cloud, kParams, cfg));
  EXPECT_TRUE(para.configure(&cloud, kParams, cfg));
  EXPECT_TRUE(vc.prepare(q, dt));
  EXPECT_TRUE(para.prepare(q, dt));
  return {eval_term(vc, q, dt, nullptr), eval_term(para, q, dt, nullptr)};
}

TEST(BoundedPerception, PlanMeanStageOneCostsAreInvariantToFeatureDensity) {
  const double dt = 0.2;  // 2.5 m/s; rho_thr = 40 deg: exceeded by features near the walls
  int checked = 0;
  for (int trial = 0; trial < 4; ++trial) {
    Rng rng(100 + trial);
    const auto sparse = corridor_features(rng, 8.0);
    const auto dense = denser(rng, sparse, 4);
    const Eigen::Matrix3Xd q = corridor_flight(0.7 * trial);
    const Costs a = stage1_costs(sparse, FeatureSum::kPlanMean, 48, q, dt);
    const Costs b = stage1_costs(dense, FeatureSum::kPlanMean, 48, q, dt);
    const Costs ta = stage1_costs(sparse, FeatureSum::kTotal, 48, q, dt);
    const Costs tb = stage1_costs(dense, FeatureSum::kTotal, 48, q, dt);
    std::printf("trial %d: plan mean f_vc %.4f -> %.4f, f_para %.4f -> %.4f; total f_vc %.1f -> %.1f\n", trial, a.vc,
                b.vc, a.para, b.para, ta.vc, tb.vc);
    ASSERT_GT(a.vc, 0.0);
    ASSERT_GT(a.para, 0.0);
    EXPECT_NEAR(b.vc / a.vc, 1.0, 0.10) << "trial " << trial;
    EXPECT_NEAR(b.para / a.para, 1.0, 0.10) << "trial " << trial;
    // The paper's sums (estimated from the same subsets) grow with the density.
    EXPECT_GT(tb.vc / ta.vc, 3.0);
    EXPECT_GT(tb.para / ta.para, 3.0);
    ++checked;
  }
  EXPECT_EQ(checked, 4);
}

// The yaw stages' covisibility over the knot perception's weighted sets (normalized by the
// mean weight sum per pair), as the planner's yaw search and yaw optimization use it.
double plan_mean_covisibility(const std::vector<Eigen::Vector3d>& pts, int k, const PositionSpline& position,
                              const std::vector<double>& yaw) {
  const FeatureCloud cloud = *FeatureCloud::build(pts, FeatureCloudConfig{});
  KnotPerception knots;
  EXPECT_TRUE(knots.configure(&cloud, kParams, 100, k));
  knots.prepare(position);
  YawCovisibilityTerm term;
  EXPECT_TRUE(term.configure(&knots));
  return term.covisibility(yaw);
}

TEST(BoundedPerception, PlanMeanYawCovisibilityIsInvariantToFeatureDensity) {
  for (int trial = 0; trial < 4; ++trial) {
    Rng rng(200 + trial);
    const auto sparse = corridor_features(rng, 8.0);
    const auto dense = denser(rng, sparse, 4);
    const PositionSpline position(corridor_flight(0.5 * trial), 0.1);
    std::vector<double> yaw(static_cast<size_t>(position.num_knot_points()));
    for (size_t i = 0; i < yaw.size(); ++i) yaw[i] = 0.6 * std::sin(0.2 * static_cast<double>(i) + trial);
    const double a = plan_mean_covisibility(sparse, 48, position, yaw);
    const double b = plan_mean_covisibility(dense, 48, position, yaw);
    ASSERT_GT(a, 0.0);
    EXPECT_NEAR(b / a, 1.0, 0.10) << "trial " << trial;
  }
}

// ---- occlusion -----------------------------------------------------------------------------

// A room 12 x 6 x 3 m at 0.1 m; the knots fly along y = 1.5 short of a wall at x in
// [5.9, 6.1] that spans y in [2.2, 6]. Features behind the wall (x in [7.5, 8], y in
// [3.5, 5.5]) are in depth of the knots near x = 5 but hidden from them.
struct WalledRoom {
  OccupancyGrid grid{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(12, 6, 3), 0.1};
  std::vector<Eigen::Vector3d> hidden, open;
  WalledRoom() {
    grid.add_box_covering(Eigen::Vector3d(6.0, 4.1, 1.5), Eigen::Vector3d(0.2, 3.8, 3.0), 0.0);
    Rng rng(5);
    for (int i = 0; i < 200; ++i) hidden.emplace_back(8.0 - rng.uniform(0.0, 0.5), rng.uniform(3.5, 5.5), rng.uniform(0.5, 2.5));
    for (int i = 0; i < 200; ++i) open.emplace_back(rng.uniform(3.0, 9.0), 0.0, rng.uniform(0.5, 2.5));  // the y = 0 wall
  }
  std::vector<Eigen::Vector3d> all() const {
    std::vector<Eigen::Vector3d> pts = hidden;
    pts.insert(pts.end(), open.begin(), open.end());
    return pts;
  }
  static bool is_hidden(std::int32_t id) { return id < 200; }
};

// Along y = 1.5 up to x = 5.5, all on the near side of the wall.
Eigen::Matrix3Xd walled_flight() {
  Eigen::Matrix3Xd q(3, 10);
  for (int i = 0; i < 10; ++i) q.col(i) = Eigen::Vector3d(1.0 + 0.5 * i, 1.5, 1.5);
  return q;
}

TEST(Occlusion, AWallBetweenKnotAndFeatureTakesItOutOfThePairSets) {
  const WalledRoom room;
  const auto pts = room.all();
  const FeatureCloud cloud = *FeatureCloud::build(pts, FeatureCloudConfig{});
  const GridLineOfSight los(&room.grid);
  PairFeatureSets blind, seeing;
  ASSERT_TRUE(blind.configure(&cloud, 5.0, 40, 512));
  ASSERT_TRUE(seeing.configure(&cloud, 5.0, 40, 512, &los));
  const Eigen::Matrix3Xd q = walled_flight();
  ASSERT_TRUE(blind.prepare(q, 0.2));
  ASSERT_TRUE(seeing.prepare(q, 0.2));
  int hidden_without = 0, hidden_with = 0, open_with = 0;
  for (int i = 0; i < blind.num_pairs(); ++i) {
    for (const std::int32_t j : blind.features(i)) hidden_without += WalledRoom::is_hidden(j);
    for (const std::int32_t j : seeing.features(i)) {
      hidden_with += WalledRoom::is_hidden(j);
      open_with += !WalledRoom::is_hidden(j);
      EXPECT_TRUE(los.clear(q.middleCols<3>(i) * knot_weights(0, 0.2), pts[static_cast<size_t>(j)]));
    }
  }
  EXPECT_GT(hidden_without, 100);  // in depth of the knots: without occlusion they count
  EXPECT_EQ(hidden_with, 0);
  EXPECT_GT(open_with, 100);
}

TEST(Occlusion, KnotPerceptionAndMetricsDoNotSeeThroughTheWall) {
  const WalledRoom room;
  const auto pts = room.all();
  const FeatureCloud cloud = *FeatureCloud::build(pts, FeatureCloudConfig{});
  const GridLineOfSight los(&room.grid);
  const PositionSpline position(walled_flight(), 0.2);
  KnotPerception knots;
  ASSERT_TRUE(knots.configure(&cloud, kParams, 40, 512, &los));
  knots.prepare(position);
  int open = 0;
  for (int k = 0; k + 1 < knots.num_knots(); ++k) {
    for (const std::int32_t j : knots.pair_features(k)) {
      EXPECT_FALSE(WalledRoom::is_hidden(j)) << "pair " << k;
      ++open;
    }
  }
  EXPECT_GT(open, 50);

  // The metrics: a camera looking along +x (towards the wall and the hidden features).
  Trajectory traj;
  traj.position = position;
  YawSpline::ControlPoints yaw = YawSpline::ControlPoints::Zero(1, position.num_control_points());
  traj.yaw = YawSpline(yaw, position.dt());
  const CameraModel camera{86.0 * M_PI / 180.0, 57.0 * M_PI / 180.0, 5.0, 20.0};
  const PerceptionMetrics through = measure_perception(traj, room.hidden, camera);
  const PerceptionMetrics blocked = measure_perception(traj, room.hidden, camera, &los);
  EXPECT_GT(through.mean_covisible_features, 10.0);
  EXPECT_EQ(blocked.mean_covisible_features, 0.0);
}

}  // namespace
}  // namespace apace

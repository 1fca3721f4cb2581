// The PAG planner end to end: the shipped benchmark, random box worlds (checked against the
// exact box geometry, not the ESDF), bad requests, budgets and determinism.
#include <gtest/gtest.h>

#include <cmath>

#include "apace/core/rng.hpp"
#include "apace/core/stopwatch.hpp"
#include "apace/planner/planner.hpp"
#include "apace/planner/planner_config.hpp"
#include "apace/scenario/scenario.hpp"
#include "support/planner_configs.hpp"

namespace apace {
namespace {

const std::string kPaperRoom = std::string(APACE_SOURCE_DIR) + "/scenarios/paper_room.yaml";

// Exact distance from p to a box rotated by yaw about +z (0 inside).
double box_distance(const BoxObstacle& b, const Eigen::Vector3d& p) {
  const double c = std::cos(b.yaw_rad), s = std::sin(b.yaw_rad);
  const Eigen::Vector3d d = p - b.center_m;
  const Eigen::Vector3d local(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
  const Eigen::Vector3d excess = (local.cwiseAbs() - b.size_m / 2).cwiseMax(0.0);
  return excess.norm();
}

double exact_clearance(const Scenario& s, const Eigen::Vector3d& p) {
  double d = std::min((p - s.world_min_m).minCoeff(), (s.world_max_m - p).minCoeff());
  for (const auto& b : s.obstacles) d = std::min(d, box_distance(b, p));
  return d;
}

Scenario empty_room() {
  Scenario s;
  s.name = "test_room";
  s.world_min_m = Eigen::Vector3d(0, 0, 0);
  s.world_max_m = Eigen::Vector3d(12, 8, 3);
  s.resolution_m = 0.1;
  s.walls_texture = Texture::kNone;
  s.feature_density_per_m2 = 0;
  s.feature_seed = 1;
  s.start_position_m = Eigen::Vector3d(1, 4, 1.2);
  s.start_yaw_rad = 0;
  s.goal_position_m = Eigen::Vector3d(11, 4, 1.2);
  s.v_max_mps = 2.0;
  s.a_max_mps2 = 2.5;
  s.yaw_rate_max_radps = 1.57;
  s.camera = CameraSpec{86, 57, 640, 480, 20, 5};
  return s;
}

using testing::request_for;

PlanResult plan(const Scenario& s, const PlannerConfig& config) {
  auto world = build_world(s);
  if (!world) {
    ADD_FAILURE() << world.error().message;
    return {};
  }
  auto planner = make_planner("pag", *world, config);
  if (!planner) {
    ADD_FAILURE() << planner.error().message;
    return {};
  }
  return (*planner)->plan(request_for(s));
}

void expect_flyable(const Scenario& s, const PlanResult& r, double margin_m) {
  ASSERT_TRUE(r.ok()) << error_name(r.summary.status) << ": " << r.summary.message;
  const Trajectory& t = r.trajectory;
  EXPECT_LT((t.position.position(0) - s.start_position_m).norm(), 1e-6);
  EXPECT_LT((t.position.position(t.duration_s()) - s.goal_position_m).norm(), 1e-6);
  EXPECT_LT(t.position.velocity(t.duration_s()).norm(), 1e-6);
  double min_clear = 1e9, vmax = 0, amax = 0, ratemax = 0;
  for (double time = 0; time <= t.duration_s(); time += 0.005) {
    const Eigen::Vector3d p = t.position.position(time);
    ASSERT_TRUE(p.allFinite());
    min_clear = std::min(min_clear, exact_clearance(s, p));
    vmax = std::max(vmax, t.position.velocity(time).norm());
    amax = std::max(amax, t.position.acceleration(time).norm());
    ratemax = std::max(ratemax, std::abs(t.yaw.velocity(time)[0]));
  }
  EXPECT_GE(min_clear, margin_m);
  EXPECT_LE(vmax, s.v_max_mps * 1.02);
  EXPECT_LE(amax, s.a_max_mps2 * 1.02);
  EXPECT_LE(ratemax, s.yaw_rate_max_radps * 1.02);
}

TEST(PagPlanner, PlansThePaperRoom) {
  auto s = load_scenario(kPaperRoom);
  ASSERT_TRUE(s) << s.error().message;
  const PlannerConfig config = testing::iteration_budgets_only();
  const PlanResult r = plan(*s, config);
  // ESDF distances are between voxel centres: exact geometry may be up to one voxel closer.
  expect_flyable(*s, r, config.validation.min_clearance_m - s->resolution_m);
  EXPECT_EQ(r.summary.returned_stage, "position");
  const double straight = (s->goal_position_m - s->start_position_m).norm();
  EXPECT_GE(r.summary.metrics.length_m, straight);
  EXPECT_LT(r.summary.metrics.length_m, 1.5 * straight);
  ASSERT_GE(r.summary.stages.size(), 3u);
  EXPECT_EQ(r.summary.stages[0].name, "frontend");
  EXPECT_EQ(r.summary.stages[1].name, "position");
  EXPECT_EQ(r.summary.stages[2].name, "yaw");
  EXPECT_GT(r.summary.stages[1].iterations, 0);
}

TEST(PagPlanner, YawLooksAlongTheFlightDirection) {
  auto s = load_scenario(kPaperRoom);
  ASSERT_TRUE(s);
  const PlanResult r = plan(*s, testing::iteration_budgets_only());
  ASSERT_TRUE(r.ok());
  // In the middle of the flight, the heading is within 45 deg of the horizontal velocity.
  int checked = 0, aligned = 0;
  for (double t = 2.0; t < r.trajectory.duration_s() - 2.0; t += 0.25) {
    const Eigen::Vector3d v = r.trajectory.position.velocity(t);
    if (v.head<2>().norm() < 0.5) continue;
    const double yaw = r.trajectory.yaw.position(t)[0];
    const double diff = std::remainder(yaw - std::atan2(v.y(), v.x()), 2 * M_PI);
    ++checked;
    if (std::abs(diff) < M_PI / 4) ++aligned;
  }
  ASSERT_GT(checked, 10);
  EXPECT_GE(aligned, checked * 8 / 10);
}

TEST(PagPlanner, RandomBoxWorldsAreCollisionFreeAndWithinLimits) {
  Rng rng(2024);
  int planned = 0;
  for (int world = 0; world < 12; ++world) {
    Scenario s = empty_room();
    const int boxes = 3 + static_cast<int>(rng.below(5));
    for (int b = 0; b < boxes; ++b) {
      BoxObstacle box;
      box.size_m = Eigen::Vector3d(rng.uniform(0.4, 1.5), rng.uniform(0.4, 2.5), rng.uniform(0.5, 3.0));
      box.center_m = Eigen::Vector3d(rng.uniform(3, 9), rng.uniform(1, 7), box.size_m.z() / 2);
      box.yaw_rad = rng.uniform(-1.0, 1.0);
      s.obstacles.push_back(box);
    }
    if (exact_clearance(s, s.start_position_m) < 0.8 || exact_clearance(s, s.goal_position_m) < 0.8) continue;
    const PlannerConfig config = testing::iteration_budgets_only();
    const PlanResult r = plan(s, config);
    if (r.summary.status == ErrorCode::kUnreachable) continue;  // boxes may wall off the goal
    SCOPED_TRACE("world " + std::to_string(world));
    expect_flyable(s, r, config.validation.min_clearance_m - s.resolution_m);
    ++planned;
  }
  EXPECT_GE(planned, 8);
}

TEST(PagPlanner, RejectsStartInsideAnObstacle) {
  Scenario s = empty_room();
  s.obstacles.push_back({"block", Eigen::Vector3d(1, 4, 1), Eigen::Vector3d(1, 1, 2), 0.0, Texture::kNone});
  const PlanResult r = plan(s, PlannerConfig{});
  EXPECT_FALSE(r.ok());
  EXPECT_FALSE(r.has_trajectory);
  EXPECT_EQ(r.summary.status, ErrorCode::kStartInCollision);
  EXPECT_NE(r.summary.message.find("inside an obstacle"), std::string::npos);
}

TEST(PagPlanner, RejectsGoalOutsideTheWorld) {
  Scenario s = empty_room();
  s.goal_position_m = Eigen::Vector3d(15, 4, 1.2);
  const PlanResult r = plan(s, PlannerConfig{});
  EXPECT_EQ(r.summary.status, ErrorCode::kGoalInCollision);
  EXPECT_NE(r.summary.message.find("outside the world"), std::string::npos);
}

TEST(PagPlanner, ReportsAnUnreachableGoal) {
  Scenario s = empty_room();
  // A wall across the whole room.
  s.obstacles.push_back({"wall", Eigen::Vector3d(6, 4, 1.5), Eigen::Vector3d(0.3, 8.2, 3.2), 0.0, Texture::kNone});
  // Proving unreachability explores every reachable voxel: give it time (and no deadline),
  // so the test does not depend on the machine's speed.
  const PlanResult r = plan(s, testing::iteration_budgets_only());
  EXPECT_EQ(r.summary.status, ErrorCode::kUnreachable);
  EXPECT_FALSE(r.has_trajectory);
}

TEST(PagPlanner, RejectsNonFiniteStart) {
  Scenario s = empty_room();
  auto world = build_world(s);
  ASSERT_TRUE(world);
  auto planner = make_planner("pag", *world, PlannerConfig{});
  ASSERT_TRUE(planner);
  PlanRequest req = request_for(s);
  req.start.velocity_mps.x() = std::nan("");
  const PlanResult r = (*planner)->plan(req);
  EXPECT_EQ(r.summary.status, ErrorCode::kInvalidArgument);
  EXPECT_FALSE(r.has_trajectory);
}

TEST(PagPlanner, UnknownPlannerNameIsAnError) {
  Scenario s = empty_room();
  auto world = build_world(s);
  ASSERT_TRUE(world);
  auto planner = make_planner("rrt", *world, PlannerConfig{});
  ASSERT_FALSE(planner);
  EXPECT_NE(planner.error().message.find("rrt"), std::string::npos);
}

TEST(PagPlanner, IterationBudgetsOnlyGiveBitIdenticalPlans) {
  auto s = load_scenario(kPaperRoom);
  ASSERT_TRUE(s);
  const PlannerConfig config = testing::iteration_budgets_only();
  const PlanResult a = plan(*s, config);
  const PlanResult b = plan(*s, config);
  ASSERT_TRUE(a.ok());
  ASSERT_TRUE(b.ok());
  ASSERT_EQ(a.trajectory.position.control_points().cols(), b.trajectory.position.control_points().cols());
  EXPECT_EQ(a.trajectory.position.dt(), b.trajectory.position.dt());
  EXPECT_TRUE((a.trajectory.position.control_points().array() == b.trajectory.position.control_points().array()).all());
  EXPECT_TRUE((a.trajectory.yaw.control_points().array() == b.trajectory.yaw.control_points().array()).all());
}

TEST(PagPlanner, StartingInMotionJoinsTheStartState) {
  Scenario s = empty_room();
  auto world = build_world(s);
  ASSERT_TRUE(world);
  auto planner = make_planner("pag", *world, testing::iteration_budgets_only());
  ASSERT_TRUE(planner);
  PlanRequest req = request_for(s);
  req.start.velocity_mps = Eigen::Vector3d(1.0, 0.3, 0.0);
  req.start.acceleration_mps2 = Eigen::Vector3d(0.2, 0.0, 0.1);
  const PlanResult r = (*planner)->plan(req);
  ASSERT_TRUE(r.ok()) << r.summary.message;
  EXPECT_LT((r.trajectory.position.velocity(0) - req.start.velocity_mps).norm(), 1e-6);
  EXPECT_LT((r.trajectory.position.acceleration(0) - req.start.acceleration_mps2).norm(), 1e-6);
}

// A replan while braking towards a goal just ahead (apace-planner's start 0.58 m before the
// goal on its last trajectory in a logged paper_room flight, offsets and state kept): the
// first optimized trajectory brakes at 2.59 m/s^2 (> 2.5 * 1.02), which only a longer
// trajectory fixes. The time stretch once judged the acceleration by its square root
// (1.018 < 1.02: "not broken") and the plan failed as infeasible.
TEST(PagPlanner, BrakingJustBeforeTheGoalStretchesTimeInsteadOfFailing) {
  Scenario s = empty_room();
  auto world = build_world(s);
  ASSERT_TRUE(world);
  auto planner = make_planner("pag", *world, testing::iteration_budgets_only());
  ASSERT_TRUE(planner);
  PlanRequest req = request_for(s);
  req.start.position_m = s.goal_position_m - Eigen::Vector3d(0.57213, 0.0642586, 0.0910100);
  req.start.velocity_mps = Eigen::Vector3d(1.53742, 0.175204, 0.241654);
  req.start.acceleration_mps2 = Eigen::Vector3d(-1.55604, -0.194351, -0.225561);
  const PlanResult r = (*planner)->plan(req);
  ASSERT_TRUE(r.ok()) << error_name(r.summary.status) << ": " << r.summary.message;
  EXPECT_GE(r.summary.time_reallocations, 1);
  EXPECT_LE(r.summary.metrics.max_acc_mps2, s.a_max_mps2 * 1.02);
  EXPECT_LT((r.trajectory.position.acceleration(0) - req.start.acceleration_mps2).norm(), 1e-6);
  EXPECT_LT((r.trajectory.position.position(r.trajectory.duration_s()) - s.goal_position_m).norm(), 1e-6);
}

TEST(PlannerConfig, ParsesOverridesAndRejectsUnknownKeys) {
  auto ok = parse_planner_config("deadline_s: 0.1\nposition: {w_collision: 5.0, max_evaluations: 50}\n", "cfg.yaml");
  ASSERT_TRUE(ok) << ok.error().message;
  EXPECT_DOUBLE_EQ(ok->deadline_s, 0.1);
  EXPECT_DOUBLE_EQ(ok->position.w_collision, 5.0);
  EXPECT_EQ(ok->position.budget.max_evaluations, 50);
  auto bad = parse_planner_config("position: {w_colision: 5.0}\n", "cfg.yaml");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("w_colision"), std::string::npos);
  EXPECT_NE(bad.error().message.find("cfg.yaml"), std::string::npos);
  auto range = parse_planner_config("deadline_s: -1\n", "cfg.yaml");
  ASSERT_FALSE(range);
  EXPECT_NE(range.error().message.find("deadline_s"), std::string::npos);
}

void expect_same_budget(const MinimizerBudget& a, const MinimizerBudget& b, const char* what) {
  SCOPED_TRACE(what);
  EXPECT_EQ(a.max_evaluations, b.max_evaluations);
  EXPECT_DOUBLE_EQ(a.max_time_s, b.max_time_s);
  EXPECT_DOUBLE_EQ(a.xtol_rel, b.xtol_rel);
  EXPECT_DOUBLE_EQ(a.ftol_rel, b.ftol_rel);
}

// config/planner.yaml documents the built-in defaults: loading it must change nothing.
TEST(PlannerConfig, ShippedConfigEqualsTheBuiltInDefaults) {
  auto c = load_planner_config(std::string(APACE_SOURCE_DIR) + "/config/planner.yaml");
  ASSERT_TRUE(c) << c.error().message;
  const PlannerConfig d;
  EXPECT_DOUBLE_EQ(c->deadline_s, d.deadline_s);
  EXPECT_DOUBLE_EQ(c->frontend.astar.clearance_m, d.frontend.astar.clearance_m);
  EXPECT_EQ(c->frontend.astar.max_expansions, d.frontend.astar.max_expansions);
  EXPECT_DOUBLE_EQ(c->frontend.astar.heuristic_weight, d.frontend.astar.heuristic_weight);
  EXPECT_DOUBLE_EQ(c->frontend.initial.knot_distance_m, d.frontend.initial.knot_distance_m);
  EXPECT_DOUBLE_EQ(c->frontend.initial.cruise_fraction, d.frontend.initial.cruise_fraction);
  EXPECT_EQ(c->frontend.initial.max_control_points, d.frontend.initial.max_control_points);
  EXPECT_DOUBLE_EQ(c->frontend.max_time_s, d.frontend.max_time_s);
  const auto& p = c->position;
  EXPECT_DOUBLE_EQ(p.w_smooth, d.position.w_smooth);
  EXPECT_DOUBLE_EQ(p.w_collision, d.position.w_collision);
  EXPECT_DOUBLE_EQ(p.w_feasibility, d.position.w_feasibility);
  EXPECT_DOUBLE_EQ(p.w_time, d.position.w_time);
  EXPECT_DOUBLE_EQ(p.clearance_m, d.position.clearance_m);
  EXPECT_EQ(p.samples_per_segment, d.position.samples_per_segment);
  EXPECT_DOUBLE_EQ(p.feasibility_margin, d.position.feasibility_margin);
  EXPECT_EQ(p.max_reallocations, d.position.max_reallocations);
  EXPECT_EQ(p.max_collision_boosts, d.position.max_collision_boosts);
  EXPECT_EQ(p.max_clearance_stretches, d.position.max_clearance_stretches);
  expect_same_budget(p.budget, d.position.budget, "position");
  EXPECT_DOUBLE_EQ(c->pag_yaw.lookahead_s, d.pag_yaw.lookahead_s);
  EXPECT_DOUBLE_EQ(c->pag_yaw.optimizer.w_smooth, d.pag_yaw.optimizer.w_smooth);
  EXPECT_DOUBLE_EQ(c->pag_yaw.optimizer.w_guide, d.pag_yaw.optimizer.w_guide);
  EXPECT_DOUBLE_EQ(c->pag_yaw.optimizer.w_rate, d.pag_yaw.optimizer.w_rate);
  EXPECT_DOUBLE_EQ(c->pag_yaw.optimizer.rate_margin, d.pag_yaw.optimizer.rate_margin);
  expect_same_budget(c->pag_yaw.optimizer.budget, d.pag_yaw.optimizer.budget, "pag_yaw");
  EXPECT_DOUBLE_EQ(c->validation.min_clearance_m, d.validation.min_clearance_m);
  EXPECT_DOUBLE_EQ(c->validation.sample_dt_s, d.validation.sample_dt_s);
  EXPECT_DOUBLE_EQ(c->validation.limit_tolerance, d.validation.limit_tolerance);
  const auto& a = c->apace;
  EXPECT_DOUBLE_EQ(a.w_vc, d.apace.w_vc);
  EXPECT_DOUBLE_EQ(a.w_para, d.apace.w_para);
  EXPECT_DOUBLE_EQ(a.a1, d.apace.a1);
  EXPECT_DOUBLE_EQ(a.a2, d.apace.a2);
  EXPECT_DOUBLE_EQ(a.rho_max_deg, d.apace.rho_max_deg);
  EXPECT_DOUBLE_EQ(a.feature_voxel_m, d.apace.feature_voxel_m);
  EXPECT_EQ(a.position_max_evaluations, d.apace.position_max_evaluations);
  EXPECT_EQ(a.max_features_per_pair, d.apace.max_features_per_pair);
  EXPECT_EQ(a.yaw_samples, d.apace.yaw_samples);
  EXPECT_DOUBLE_EQ(a.w_guide, d.apace.w_guide);
  EXPECT_DOUBLE_EQ(a.w_covisibility, d.apace.w_covisibility);
  EXPECT_DOUBLE_EQ(a.search_max_time_s, d.apace.search_max_time_s);
  EXPECT_DOUBLE_EQ(a.yaw_optimizer.w_smooth, d.apace.yaw_optimizer.w_smooth);
  EXPECT_DOUBLE_EQ(a.yaw_optimizer.w_rate, d.apace.yaw_optimizer.w_rate);
  expect_same_budget(a.yaw_optimizer.budget, d.apace.yaw_optimizer.budget, "apace yaw");
  EXPECT_DOUBLE_EQ(c->paw.deadline_s, d.paw.deadline_s);
  EXPECT_DOUBLE_EQ(c->paw.optimizer.w_smooth, d.paw.optimizer.w_smooth);
  EXPECT_DOUBLE_EQ(c->paw.optimizer.w_rate, d.paw.optimizer.w_rate);
  EXPECT_DOUBLE_EQ(c->paw.optimizer.w_covis, d.paw.optimizer.w_covis);
  expect_same_budget(c->paw.optimizer.budget, d.paw.optimizer.budget, "paw");
}

}  // namespace
}  // namespace apace

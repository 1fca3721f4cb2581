// hil/ closed-loop evaluation: the vehicle tracks a plan, a run is a pure function of its
// seed (same seed -> identical metrics), runs facing only bare walls fail as lost, and the
// statistics skip failed runs.
#include <gtest/gtest.h>

#include <cmath>

#include "apace/hil/evaluation.hpp"
#include "apace/planner/planner.hpp"
#include "support/planner_configs.hpp"
#include "support/render_scenes.hpp"

namespace apace {
namespace {

// A 12 x 6 x 3 m room, 4 m flight past a pile of boxes at 2 m/s; walls and boxes all with
// the given texture.
Scenario small_room(Texture pile) {
  Scenario s = testing::bare_room({-6, -3, 0}, {6, 3, 3});
  s.walls_texture = pile;
  s.resolution_m = 0.1;
  s.obstacles.push_back(testing::box({0.0, 1.2, 1.0}, {1.5, 1.2, 2.0}, pile));
  s.obstacles.push_back(testing::box({0.0, -2.4, 0.8}, {1.2, 0.8, 1.6}, pile));
  s.start_position_m = {-2.0, 0.0, 1.2};
  s.goal_position_m = {2.0, 0.0, 1.2};
  s.v_max_mps = 2.0;
  s.features = sample_surface_features(s);
  return s;
}

Trajectory plan(const Scenario& s) {
  auto world = build_world(s);
  EXPECT_TRUE(world.has_value());
  auto planner = make_planner("pag", *world, testing::iteration_budgets_only());
  EXPECT_TRUE(planner.has_value());
  const PlanResult r = (*planner)->plan(testing::request_for(s));
  EXPECT_TRUE(r.ok()) << r.summary.message;
  return r.trajectory;
}

TEST(Vehicle, TracksThePlanClosely) {
  const Scenario s = small_room(Texture::kRich);
  const Trajectory traj = plan(s);
  VehicleParams quiet;
  quiet.disturbance_sigma_mps2 = 0.0;
  QuadrotorSim sim(quiet, ControllerGains{}, 1);
  sim.reset(traj);
  double worst = 0;
  while (sim.time_s() < traj.duration_s()) {
    sim.step(traj, 0.002);
    worst = std::max(worst, (sim.state().p - traj.position.position(sim.time_s())).norm());
  }
  EXPECT_LT(worst, 0.10);
  // Body x follows the planned yaw; body z the thrust direction.
  const double yaw = std::atan2(sim.state().R(1, 0), sim.state().R(0, 0));
  EXPECT_NEAR(std::remainder(yaw - traj.yaw.position(traj.duration_s())(0), 2 * M_PI), 0.0, 0.05);
  EXPECT_NEAR(sim.state().R.determinant(), 1.0, 1e-9);
}

// apace-sim's use: hover at a start, then fly to a fixed setpoint (position + yaw).
TEST(Vehicle, HoversThenReachesAFixedSetpoint) {
  VehicleParams vp;
  vp.disturbance_sigma_mps2 = 0.0;
  QuadrotorSim sim(vp, ControllerGains{}, 1);
  const Eigen::Vector3d start(-2.0, 1.0, 1.3);
  sim.reset(start, 0.5);
  FlatReference hover;
  hover.p = start;
  hover.yaw_rad = 0.5;
  for (int i = 0; i < 500; ++i) sim.step(hover, 0.002);
  EXPECT_LT((sim.state().p - start).norm(), 1e-6);
  EXPECT_NEAR(std::atan2(sim.state().R(1, 0), sim.state().R(0, 0)), 0.5, 1e-6);
  FlatReference target = hover;
  target.p = start + Eigen::Vector3d(1.0, -0.5, 0.3);
  target.yaw_rad = 1.0;
  for (int i = 0; i < 2500; ++i) sim.step(target, 0.002);  // 5 s
  EXPECT_LT((sim.state().p - target.p).norm(), 0.02);
  EXPECT_LT(sim.state().v.norm(), 0.02);
  EXPECT_NEAR(std::atan2(sim.state().R(1, 0), sim.state().R(0, 0)), 1.0, 0.02);
}

TEST(Evaluation, SameSeedSameMetricsAndRichSceneIsTracked) {
  const Scenario s = small_room(Texture::kRich);
  const Trajectory traj = plan(s);
  const EvalConfig cfg;
  auto a = run_closed_loop(s, traj, cfg, 42);
  auto b = run_closed_loop(s, traj, cfg, 42);
  ASSERT_TRUE(a.has_value()) << a.error().message;
  ASSERT_TRUE(b.has_value());
  EXPECT_EQ(a->rmse_m, b->rmse_m);
  EXPECT_EQ(a->goal_error_m, b->goal_error_m);
  EXPECT_EQ(a->wrong_inliers, b->wrong_inliers);
  ASSERT_EQ(a->samples.size(), b->samples.size());
  for (std::size_t i = 0; i < a->samples.size(); ++i) {
    EXPECT_EQ(a->samples[i].p_true, b->samples[i].p_true);
    EXPECT_EQ(a->samples[i].p_est, b->samples[i].p_est);
    EXPECT_EQ(a->samples[i].matched, b->samples[i].matched);
  }
  // A different seed is a different run.
  auto c = run_closed_loop(s, traj, cfg, 43);
  ASSERT_TRUE(c.has_value());
  EXPECT_NE(a->samples.back().p_true, c->samples.back().p_true);
  // Rich scene: tracked throughout; frames at the camera rate over the flight and settling.
  EXPECT_FALSE(a->fail) << a->fail_reason;
  EXPECT_LT(a->rmse_m, 0.3);
  EXPECT_EQ(a->lost_s, 0.0);
  EXPECT_EQ(static_cast<int>(a->samples.size()),
            static_cast<int>(std::floor((traj.duration_s() + cfg.settle_s) * s.camera.rate_hz + 1e-9)) + 1);
  EXPECT_GT(a->inliers, 1000);
  EXPECT_LT(a->wrong_inlier_share(), 0.2);
}

// A bare room gives the VO nothing to start a map from: every frame initializing, the run a
// failure of its own kind (no estimate at all), and the statistics skip it.
TEST(Evaluation, BareSceneNeverInitializesAndStatisticsSkipFailures) {
  const Scenario s = small_room(Texture::kNone);
  const Trajectory traj = plan(s);
  auto r = run_closed_loop(s, traj, EvalConfig{}, 1);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_TRUE(r->fail);
  EXPECT_EQ(r->fail_reason, "never_initialized");
  EXPECT_EQ(r->max_lost_s, 0.0);
  EXPECT_NEAR(r->init_s, static_cast<double>(r->samples.size()) / s.camera.rate_hz, 1e-9);
  EXPECT_TRUE(std::isnan(r->rmse_m));
  RunResult ok;
  ok.rmse_m = 0.2, ok.goal_error_m = 0.3;
  RunResult ok2 = ok;
  ok2.rmse_m = 0.4, ok2.goal_error_m = 0.5;
  const RunStatistics st = summarize_runs({*r, ok, ok2});
  EXPECT_EQ(st.runs, 3);
  EXPECT_EQ(st.fail, 1);
  EXPECT_NEAR(st.rmse_avg_m, 0.3, 1e-12);
  EXPECT_NEAR(st.rmse_std_m, std::sqrt(0.02), 1e-12);
  EXPECT_NEAR(st.ge_avg_m, 0.4, 1e-12);
  EXPECT_TRUE(std::isnan(summarize_runs({*r}).rmse_avg_m));
}

TEST(Evaluation, BadInputIsAnError) {
  const Scenario s = small_room(Texture::kRich);
  EXPECT_FALSE(run_closed_loop(s, Trajectory{}, EvalConfig{}, 1).has_value());
  EvalConfig bad;
  bad.sim_dt_s = 0;
  EXPECT_FALSE(run_closed_loop(s, plan(s), bad, 1).has_value());
  EvalConfig long_exposure;
  long_exposure.exposure_s = 0.06;  // longer than a 20 Hz frame
  EXPECT_FALSE(run_closed_loop(s, plan(s), long_exposure, 1).has_value());
}

}  // namespace
}  // namespace apace

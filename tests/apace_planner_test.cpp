// APACE and PAW end to end on the shipped benchmark, with iteration budgets only (so the
// results do not depend on the machine's load), plus the anytime and bad-input behaviour.
#include <gtest/gtest.h>

#include <cmath>

#include "apace/planner/perception_metrics.hpp"
#include "apace/planner/planner.hpp"
#include "apace/scenario/scenario.hpp"
#include "support/planner_configs.hpp"

namespace apace {
namespace {

const std::string kPaperRoom = std::string(APACE_SOURCE_DIR) + "/scenarios/paper_room.yaml";

PlannerConfig deterministic_config() { return testing::iteration_budgets_only(); }

using testing::request_for;

struct Planned {
  PlanResult result;
  PerceptionMetrics perception;
};

Planned plan_with(const std::string& name, const Scenario& s, const PlannerConfig& config) {
  Planned out;
  auto world = build_world(s);
  if (!world) {
    ADD_FAILURE() << world.error().message;
    return out;
  }
  auto planner = make_planner(name, *world, config);
  if (!planner) {
    ADD_FAILURE() << planner.error().message;
    return out;
  }
  out.result = (*planner)->plan(request_for(s));
  const GridLineOfSight line_of_sight(&world->esdf.grid());
  if (out.result.has_trajectory) {
    out.perception = measure_perception(out.result.trajectory, world->features_m, world->camera, &line_of_sight);
  }
  return out;
}

class PaperRoom : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto s = load_scenario(kPaperRoom);
    ASSERT_TRUE(s) << s.error().message;
    scenario_ = new Scenario(std::move(*s));
    pag_ = new Planned(plan_with("pag", *scenario_, deterministic_config()));
    apace_ = new Planned(plan_with("apace", *scenario_, deterministic_config()));
  }
  static void TearDownTestSuite() {
    delete scenario_;
    delete pag_;
    delete apace_;
  }
  static Scenario* scenario_;
  static Planned* pag_;
  static Planned* apace_;
};
Scenario* PaperRoom::scenario_ = nullptr;
Planned* PaperRoom::pag_ = nullptr;
Planned* PaperRoom::apace_ = nullptr;

TEST_F(PaperRoom, ApacePlansAValidTrajectoryThroughAllStages) {
  const PlanResult& r = apace_->result;
  ASSERT_TRUE(r.ok()) << r.summary.message;
  ASSERT_EQ(r.summary.stages.size(), 4u);
  EXPECT_EQ(r.summary.stages[0].name, "frontend");
  EXPECT_EQ(r.summary.stages[1].name, "position");
  EXPECT_EQ(r.summary.stages[2].name, "yaw_search");
  EXPECT_EQ(r.summary.stages[3].name, "yaw");
  EXPECT_EQ(r.summary.returned_stage, "position");
  EXPECT_TRUE(r.summary.warnings.empty()) << r.summary.warnings.front();
  EXPECT_LE(r.summary.metrics.max_yaw_rate_radps, scenario_->yaw_rate_max_radps * 1.02);
  EXPECT_LE(r.summary.metrics.max_speed_mps, scenario_->v_max_mps * 1.02);
  EXPECT_GE(r.summary.metrics.min_clearance_m, 0.3);
  EXPECT_GT(r.summary.yaw_search_gain, 0.0);
}

TEST_F(PaperRoom, ApaceKeepsMoreCovisibleFeaturesThanPag) {
  ASSERT_TRUE(pag_->result.ok());
  ASSERT_TRUE(apace_->result.ok());
  EXPECT_GT(apace_->perception.min_covisible_features, pag_->perception.min_covisible_features);
  EXPECT_GT(apace_->perception.mean_covisible_features, pag_->perception.mean_covisible_features);
}

TEST_F(PaperRoom, ApaceHasLowerMaxParallaxThanPag) {
  ASSERT_TRUE(pag_->result.ok());
  ASSERT_TRUE(apace_->result.ok());
  EXPECT_LT(apace_->perception.max_parallax_deg, pag_->perception.max_parallax_deg);
}

TEST_F(PaperRoom, ApaceTakesALongerPerceptionAwareRoute) {
  // The paper: PAG 18.3 m, APACE 19.9 m at 2 m/s.
  EXPECT_GT(apace_->result.summary.metrics.length_m, pag_->result.summary.metrics.length_m + 0.3);
}

TEST_F(PaperRoom, SameInputGivesBitIdenticalApacePlans) {
  const Planned again = plan_with("apace", *scenario_, deterministic_config());
  ASSERT_TRUE(again.result.ok());
  const auto& a = apace_->result.trajectory;
  const auto& b = again.result.trajectory;
  ASSERT_EQ(a.position.num_control_points(), b.position.num_control_points());
  EXPECT_TRUE((a.position.control_points().array() == b.position.control_points().array()).all());
  EXPECT_TRUE((a.yaw.control_points().array() == b.yaw.control_points().array()).all());
}

TEST_F(PaperRoom, YawSamplesSetTheSearchResolution) {
  PlannerConfig config = deterministic_config();
  config.apace.yaw_samples = 48;
  const Planned fine = plan_with("apace", *scenario_, config);
  ASSERT_TRUE(fine.result.ok()) << fine.result.summary.message;
  ASSERT_EQ(fine.result.summary.stages.size(), 4u);
  // Edges scored: candidates^2 per knot pair. At 12 samples the rate limit raises the count
  // to ceil(2 pi / (yaw_rate_max dt)); 48 is above that here, so it sets the count.
  const int knots = fine.result.trajectory.position.num_knot_points();
  const double step = scenario_->yaw_rate_max_radps * fine.result.trajectory.position.dt();
  const int coarse_n = static_cast<int>(std::ceil(2.0 * M_PI / step - 1e-9));
  ASSERT_LT(coarse_n, 48);
  EXPECT_EQ(apace_->result.summary.stages[2].iterations, coarse_n * coarse_n * (knots - 2) + coarse_n);
  EXPECT_EQ(fine.result.summary.stages[2].iterations, 48 * 48 * (knots - 2) + 48);
}

TEST(ApacePlanner, EmptyFeatureCloudGivesAValidTrajectoryWithAWarning) {
  auto s = load_scenario(kPaperRoom);
  ASSERT_TRUE(s);
  s->features.clear();
  const Planned p = plan_with("apace", *s, deterministic_config());
  ASSERT_TRUE(p.result.ok()) << p.result.summary.message;
  bool warned = false;
  for (const auto& w : p.result.summary.warnings) warned |= w.find("empty feature cloud") != std::string::npos;
  EXPECT_TRUE(warned);
  for (double t = 0; t <= p.result.trajectory.duration_s(); t += 0.05) {
    ASSERT_TRUE(std::isfinite(p.result.trajectory.yaw.position(t)[0]));
  }
}

TEST(ApacePlanner, StartInCollisionIsAnError) {
  auto s = load_scenario(kPaperRoom);
  ASSERT_TRUE(s);
  s->start_position_m = s->obstacles.front().center_m;
  const Planned p = plan_with("apace", *s, deterministic_config());
  EXPECT_FALSE(p.result.has_trajectory);
  EXPECT_EQ(p.result.summary.status, ErrorCode::kStartInCollision);
}

TEST(PawPlanner, KeepsThePerceptionAgnosticPathAndRespectsTheYawRate) {
  auto s = load_scenario(kPaperRoom);
  ASSERT_TRUE(s);
  PlannerConfig config = deterministic_config();
  config.paw.optimizer.budget.max_evaluations = 15;  // correctness here, not convergence
  const Planned paw = plan_with("paw", *s, config);
  const Planned pag = plan_with("pag", *s, config);
  ASSERT_TRUE(paw.result.ok()) << paw.result.summary.message;
  ASSERT_TRUE(pag.result.ok());
  EXPECT_TRUE((paw.result.trajectory.position.control_points().array() ==
               pag.result.trajectory.position.control_points().array()).all());
  EXPECT_LE(paw.result.summary.metrics.max_yaw_rate_radps, s->yaw_rate_max_radps * 1.02);
  EXPECT_GT(paw.result.summary.stages.back().iterations, 0);
  // The same down-sampled cloud as APACE's, not the raw one.
  const Planned apace = plan_with("apace", *s, config);
  EXPECT_EQ(paw.result.summary.planning_features, apace.result.summary.planning_features);
  EXPECT_GT(paw.result.summary.planning_features, 0);
  EXPECT_LT(paw.result.summary.planning_features, static_cast<int>(s->features.size()));
}

}  // namespace
}  // namespace apace

#pragma once
// APACE: stage 1 with the perception terms (vertical covisibility, parallax), then the yaw
// primitive graph search and the yaw optimization with the covisibility reward.
#include <optional>
#include <vector>

#include "apace/features/feature_cloud.hpp"
#include "apace/map/line_of_sight.hpp"
#include "apace/perception_cost/parallax_cost.hpp"
#include "apace/perception_cost/vertical_covisibility_cost.hpp"
#include "apace/planner/planner.hpp"
#include "apace/yaw/yaw_graph_search.hpp"
#include "apace/planner/knot_perception.hpp"
#include "plan_clock.hpp"
#include "position_pipeline.hpp"
#include "apace/planner/yaw_covisibility_term.hpp"

namespace apace {

class ApacePlanner final : public Planner {
 public:
  Status configure(const PlanningWorld* world, const PlannerConfig& config);
  std::string_view name() const noexcept override { return "apace"; }
  PlanResult plan(const PlanRequest& request) override;

 private:
  bool search_yaw(const PlanRequest& request, const PlanClock& clock, PlanSummary& summary, const Trajectory& traj);
  void optimize_yaw(const PlanRequest& request, const PlanClock& clock, PlanSummary& summary, Trajectory* traj);

  PlannerConfig config_;
  const PlanningWorld* world_ = nullptr;
  FeatureCloud cloud_;
  std::optional<GridLineOfSight> line_of_sight_;  // occlusion on the world's occupancy grid
  VisibilityParams params_{};
  PositionPipeline pipeline_;
  std::optional<VerticalCovisibilityCost> vc_;
  std::optional<ParallaxCost> para_;
  KnotPerception knots_;
  YawGraphSearch search_;
  YawOptimizer yaw_;
  YawCovisibilityTerm covisibility_;
  std::vector<double> guide_;          // yaw per knot: the searched primitives (unwrapped)
  // Yaw search scratch: per-candidate visibility of one knot pair's features (features x
  // candidates) and the candidates' optical and left axes.
  Eigen::MatrixXd v_now_, v_next_, v_scratch_;
  Eigen::Matrix3Xd cand_n2_, cand_n3_;
};

}  // namespace apace

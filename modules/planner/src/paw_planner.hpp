#pragma once
#include "apace/features/feature_cloud.hpp"
#include "apace/planner/planner.hpp"
#include "plan_clock.hpp"
#include "position_pipeline.hpp"

namespace apace {

// PAW: the perception-agnostic position trajectory of the shared pipeline (the same front end
// and stage 1 as PAG, no perception terms), kept fixed; the yaw is optimized for covisibility
// of consecutive camera frames over all features of the planning cloud, the down-sampled
// cloud APACE plans over (modules/yaw/README.md, "PAW").
class PawPlanner final : public Planner {
 public:
  Status configure(const PlanningWorld* world, const PlannerConfig& config);
  std::string_view name() const noexcept override { return "paw"; }
  PlanResult plan(const PlanRequest& request) override;

 private:
  PlannerConfig config_;
  const PlanningWorld* world_ = nullptr;
  PositionPipeline pipeline_;
  FeatureCloud cloud_;
  PawYawOptimizer yaw_;
};

}  // namespace apace

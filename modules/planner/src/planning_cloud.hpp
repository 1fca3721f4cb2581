#pragma once
// The feature cloud every perception-aware planner plans over: the world's features
// down-sampled to one per apace.feature_voxel_m voxel. APACE and PAW use the same one, as the
// paper gives all methods an identical input cloud.
#include "apace/features/feature_cloud.hpp"
#include "apace/planner/planner.hpp"
#include "apace/planner/planning_world.hpp"

namespace apace {

Result<FeatureCloud> build_planning_cloud(const PlanningWorld& world, const PlannerConfig& config);

}  // namespace apace

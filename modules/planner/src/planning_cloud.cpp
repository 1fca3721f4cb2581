#include "planning_cloud.hpp"

#include <algorithm>

namespace apace {

Result<FeatureCloud> build_planning_cloud(const PlanningWorld& world, const PlannerConfig& config) {
  FeatureCloudConfig fc;
  fc.voxel_m = config.apace.feature_voxel_m;
  fc.cell_m = std::max(0.5, world.camera.depth_m / 2.0);
  return FeatureCloud::build(world.features_m, fc);
}

}  // namespace apace

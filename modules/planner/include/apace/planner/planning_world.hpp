#pragma once
// What every planner plans in: the ESDF of the prior map, the feature cloud, the vehicle's
// limits and the camera. Built once per map (allocates), then shared read-only by planners.
#include <Eigen/Core>
#include <vector>

#include "apace/core/error.hpp"
#include "apace/map/esdf.hpp"

namespace apace {

struct Scenario;

struct CameraModel {
  double hfov_rad = 1.5;
  double vfov_rad = 1.0;
  double depth_m = 5.0;
  double rate_hz = 20.0;
};

struct VehicleLimits {
  double v_max_mps = 2.0;
  double a_max_mps2 = 2.5;
  double yaw_rate_max_radps = 1.57;
};

struct PlanningWorld {
  Esdf esdf;
  std::vector<Eigen::Vector3d> features_m;  // world frame, ENU
  VehicleLimits limits;
  CameraModel camera;
};

// Rasterizes the scenario's boxes at its resolution, marking every voxel a box overlaps
// (OccupancyGrid::add_box_covering: the map covers the obstacles, so its certified clearance
// holds on the exact geometry; the room's walls are implicit in the grid), and builds the ESDF.
Result<PlanningWorld> build_world(const Scenario& scenario);

}  // namespace apace

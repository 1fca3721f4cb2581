#pragma once
// What the camera really sees along a trajectory, with the exact pinhole frustum (not the
// planner's smooth model): features covisible between consecutive frames at the camera
// rate, and the largest parallax angle of a covisible feature between those frames. With a
// line of sight, a feature an obstacle hides from the camera is not seen.
#include <Eigen/Core>
#include <span>
#include <vector>

#include "apace/map/line_of_sight.hpp"
#include "apace/planner/planning_world.hpp"
#include "apace/planner/trajectory.hpp"

namespace apace {

struct PerceptionMetrics {
  int frames = 0;                       // camera frames sampled at camera.rate_hz
  double mean_covisible_features = 0.0;  // per consecutive frame pair
  int min_covisible_features = 0;
  double max_parallax_deg = 0.0;         // over covisible features of consecutive frames
  std::vector<int> covisible_per_pair;   // one per consecutive frame pair
};

PerceptionMetrics measure_perception(const Trajectory& traj, std::span<const Eigen::Vector3d> features,
                                     const CameraModel& camera, const LineOfSight* line_of_sight = nullptr);

}  // namespace apace

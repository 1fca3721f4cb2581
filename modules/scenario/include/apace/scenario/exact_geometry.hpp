#pragma once
// The scenario's obstacles as exact solids, for judging trajectories against what is really
// there rather than against a voxel map: signed distance to every (yawed) box and to the
// world box's walls, floor and ceiling. Distance > 0 in free space, < 0 inside a box or
// outside the world.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "apace/scenario/scenario.hpp"

namespace apace {

// Signed distance from p to a box (negative inside: minus the depth to the nearest face).
double box_signed_distance(const BoxObstacle& box, const Eigen::Vector3d& p_m) noexcept;

struct NearestObstacle {
  double distance_m = 0.0;  // signed
  int obstacle = -1;        // index into Scenario::obstacles; -1: the world box's walls
};

class ExactGeometry {
 public:
  ExactGeometry() = default;
  explicit ExactGeometry(const Scenario& scenario);

  double distance(const Eigen::Vector3d& p_m) const noexcept { return nearest(p_m).distance_m; }
  NearestObstacle nearest(const Eigen::Vector3d& p_m) const noexcept;
  // "walls" for -1, else the obstacle's name (or "obstacles[i]" when it has none).
  std::string obstacle_name(int obstacle) const;

 private:
  struct Solid {
    Eigen::Vector3d center_m, half_m;
    double cos_yaw = 1.0, sin_yaw = 0.0;
  };
  Eigen::Vector3d world_min_m_ = Eigen::Vector3d::Zero(), world_max_m_ = Eigen::Vector3d::Zero();
  std::vector<Solid> solids_;
  std::vector<std::string> names_;
};

}  // namespace apace

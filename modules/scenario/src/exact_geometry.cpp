#include "apace/scenario/exact_geometry.hpp"

#include <algorithm>
#include <cmath>

namespace apace {
namespace {

double solid_distance(const Eigen::Vector3d& center, const Eigen::Vector3d& half, double c, double s,
                      const Eigen::Vector3d& p) noexcept {
  const Eigen::Vector3d d = p - center;
  // Into the box's frame: rotate by -yaw about +z.
  const Eigen::Vector3d local(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
  const Eigen::Vector3d q = local.cwiseAbs() - half;
  const double outside = q.cwiseMax(0.0).norm();
  const double inside = std::min(q.maxCoeff(), 0.0);
  return outside + inside;
}

}  // namespace

double box_signed_distance(const BoxObstacle& box, const Eigen::Vector3d& p_m) noexcept {
  return solid_distance(box.center_m, 0.5 * box.size_m, std::cos(box.yaw_rad), std::sin(box.yaw_rad), p_m);
}

ExactGeometry::ExactGeometry(const Scenario& s) : world_min_m_(s.world_min_m), world_max_m_(s.world_max_m) {
  solids_.reserve(s.obstacles.size());
  names_.reserve(s.obstacles.size());
  for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
    const BoxObstacle& b = s.obstacles[i];
    solids_.push_back({b.center_m, 0.5 * b.size_m, std::cos(b.yaw_rad), std::sin(b.yaw_rad)});
    names_.push_back(b.name.empty() ? "obstacles[" + std::to_string(i) + "]" : b.name);
  }
}

NearestObstacle ExactGeometry::nearest(const Eigen::Vector3d& p) const noexcept {
  // Walls, floor and ceiling: the distance to the world box's nearest face from inside
  // (negative outside it).
  const Eigen::Vector3d to_min = p - world_min_m_;
  const Eigen::Vector3d to_max = world_max_m_ - p;
  NearestObstacle best{std::min(to_min.minCoeff(), to_max.minCoeff()), -1};
  for (std::size_t i = 0; i < solids_.size(); ++i) {
    const Solid& b = solids_[i];
    const double d = solid_distance(b.center_m, b.half_m, b.cos_yaw, b.sin_yaw, p);
    if (d < best.distance_m) best = {d, static_cast<int>(i)};
  }
  return best;
}

std::string ExactGeometry::obstacle_name(int obstacle) const {
  if (obstacle < 0 || static_cast<std::size_t>(obstacle) >= names_.size()) return "walls";
  return names_[static_cast<std::size_t>(obstacle)];
}

}  // namespace apace

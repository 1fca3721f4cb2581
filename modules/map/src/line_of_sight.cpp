#include "apace/map/line_of_sight.hpp"

#include <cmath>
#include <cstdint>
#include <limits>

namespace apace {

GridLineOfSight::GridLineOfSight(const OccupancyGrid* grid, double end_margin_m) noexcept
    : grid_(grid), margin_(end_margin_m >= 0.0 ? end_margin_m : 2.0 * grid->resolution_m()) {}

bool GridLineOfSight::clear(const Eigen::Vector3d& from_m, const Eigen::Vector3d& to_m) const noexcept {
  if (!from_m.allFinite() || !to_m.allFinite()) return false;
  const Eigen::Vector3d d = to_m - from_m;
  const double length = d.norm();
  Eigen::Vector3i idx = grid_->index_of(from_m);
  if (grid_->occupied(idx)) return false;
  if (length <= margin_) return true;
  const double t_end = (length - margin_) / length;  // segment parameter where testing stops
  const double res = grid_->resolution_m();
  const Eigen::Vector3d& origin = grid_->min_m();
  // Walks linear voxel indices: out of the grid is occupied (the world's walls).
  const Eigen::Vector3i& size = grid_->size();
  const std::uint8_t* occ = grid_->data();
  const std::int64_t stride[3] = {1, size.x(), static_cast<std::int64_t>(size.x()) * size.y()};
  std::int64_t lin = grid_->linear(idx);
  int step[3];
  double t_max[3], t_delta[3];
  for (int a = 0; a < 3; ++a) {
    if (d[a] > 0.0) {
      step[a] = 1;
      t_max[a] = (origin[a] + (idx[a] + 1) * res - from_m[a]) / d[a];
      t_delta[a] = res / d[a];
    } else if (d[a] < 0.0) {
      step[a] = -1;
      t_max[a] = (origin[a] + idx[a] * res - from_m[a]) / d[a];
      t_delta[a] = -res / d[a];
    } else {
      step[a] = 0;
      t_max[a] = std::numeric_limits<double>::infinity();
      t_delta[a] = std::numeric_limits<double>::infinity();
    }
  }
  for (;;) {
    int a = 0;
    if (t_max[1] < t_max[a]) a = 1;
    if (t_max[2] < t_max[a]) a = 2;
    if (!(t_max[a] < t_end)) return true;  // the next voxel starts past the tested stretch
    idx[a] += step[a];
    if (idx[a] < 0 || idx[a] >= size[a]) return false;
    lin += step[a] * stride[a];
    if (occ[lin] != 0) return false;
    t_max[a] += t_delta[a];
  }
}

}  // namespace apace

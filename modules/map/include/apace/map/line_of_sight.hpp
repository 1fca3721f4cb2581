#pragma once
// Occlusion: can a camera at `from` see a feature at `to`? The perception terms and metrics
// ask through this interface, so the prior map's grid and an online map answer alike.
//
// GridLineOfSight walks the voxels the segment crosses (Amanatides-Woo traversal) and calls
// it blocked when one of them is occupied. The last end_margin_m before the feature are not
// tested: a feature lies on an obstacle's surface, and the occupied voxels covering that
// surface reach up to a voxel diagonal out of it. The price of the margin: a wall thinner
// than it, right in front of a feature, is not seen; a line of sight grazing a surface at
// a shallow angle, within a voxel of it, counts as blocked. A camera inside an occupied
// voxel sees nothing. Never allocates; safe to call from several threads.
#include <Eigen/Core>

#include "apace/map/occupancy_grid.hpp"

namespace apace {

class LineOfSight {
 public:
  virtual ~LineOfSight() = default;
  virtual bool clear(const Eigen::Vector3d& from_m, const Eigen::Vector3d& to_m) const noexcept = 0;
};

class GridLineOfSight final : public LineOfSight {
 public:
  // The grid must outlive this object. end_margin_m < 0 selects the default, 2 voxels.
  explicit GridLineOfSight(const OccupancyGrid* grid, double end_margin_m = -1.0) noexcept;
  bool clear(const Eigen::Vector3d& from_m, const Eigen::Vector3d& to_m) const noexcept override;
  double end_margin_m() const noexcept { return margin_; }

 private:
  const OccupancyGrid* grid_;
  double margin_;
};

}  // namespace apace

#pragma once
// Signed Euclidean distance field over an OccupancyGrid, exact at voxel centres
// (Felzenszwalb-Huttenlocher separable squared-distance transform, O(voxels)).
// distance > 0 in free space: distance from the voxel centre to the nearest occupied voxel
// centre (including the implicit walls outside the world box); distance < 0 inside obstacles:
// minus the distance to the nearest free voxel centre. Queries between centres are trilinear;
// the gradient is that of the trilinear interpolant. Queries outside the world return a
// negative distance growing with the distance to the box, with a gradient pointing inwards,
// so optimizers are pushed back into the room.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "apace/map/occupancy_grid.hpp"

namespace apace {

class Esdf {
 public:
  Esdf() = default;
  explicit Esdf(const OccupancyGrid& grid);  // builds the field; allocates once

  const OccupancyGrid& grid() const noexcept { return grid_; }
  double voxel_distance(const Eigen::Vector3i& idx) const noexcept;  // at a voxel centre
  double distance(const Eigen::Vector3d& p_m) const noexcept;
  // A figure that is >= needed_m only if the distance from p to every occupied voxel cube (and
  // the world's walls) is >= needed_m: the ESDF itself where it is at least needed_m plus its
  // worst error against the cubes (twice the voxel's half diagonal: centre-to-centre
  // distances, then trilinear interpolation), else the exact distance to the cubes
  // (OccupancyGrid::occupied_distance). On a grid whose cubes cover the obstacles
  // (add_box_covering) that certifies the true clearance.
  double certified_distance(const Eigen::Vector3d& p_m, double needed_m) const noexcept {
    return certify(p_m, distance(p_m), needed_m);
  }
  // The same from an already computed distance(p_m).
  double certify(const Eigen::Vector3d& p_m, double esdf_m, double needed_m) const noexcept;
  // The ESDF's worst overestimate of the distance to the occupied cubes: sqrt(3) x resolution.
  double error_bound_m() const noexcept;
  // Returns the distance and writes its gradient (unit-ish vector, metres per metre).
  double distance_and_gradient(const Eigen::Vector3d& p_m, Eigen::Vector3d* grad) const noexcept;

 private:
  // Trilinear interpolant of the padded field at a point inside the world box.
  double interpolate(const Eigen::Vector3d& p_m, Eigen::Vector3d* grad) const noexcept;
  std::int64_t padded_linear(const Eigen::Vector3i& pidx) const noexcept {
    return pidx.x() + static_cast<std::int64_t>(psize_.x()) *
                          (pidx.y() + static_cast<std::int64_t>(psize_.y()) * pidx.z());
  }

  OccupancyGrid grid_;
  // Signed, one per voxel, x fastest, on the grid padded by one layer of (occupied) wall
  // voxels on each side: padded index = voxel index + 1, padded size = size + 2.
  std::vector<float> dist_m_;
  Eigen::Vector3i psize_ = Eigen::Vector3i::Zero();
};

}  // namespace apace

#pragma once
// Occupancy voxels of a bounded world (ENU, metres). Voxel (i, j, k) has its centre at
// min_m + (index + 0.5) * resolution_m. Everything outside [min_m, max_m] counts as occupied:
// the world box is a room whose walls, floor and ceiling are obstacles.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace apace {

class OccupancyGrid {
 public:
  OccupancyGrid() = default;
  // size = ceil((max - min) / resolution) voxels per axis (at least 1).
  OccupancyGrid(const Eigen::Vector3d& min_m, const Eigen::Vector3d& max_m, double resolution_m);

  // Marks every voxel whose centre lies inside the box inflated by `inflation_m`
  // (box axis-aligned after a rotation of yaw_rad about +z around its centre).
  void add_box(const Eigen::Vector3d& center_m, const Eigen::Vector3d& size_m, double yaw_rad,
               double inflation_m = 0.0);

  // Marks every voxel whose cube overlaps the box (more than touching): the occupied cubes
  // then cover the box, so a distance to them never exceeds the distance to the box. What
  // the planner's map uses (a depth map marks the voxels its points fall in, the same sense).
  void add_box_covering(const Eigen::Vector3d& center_m, const Eigen::Vector3d& size_m, double yaw_rad);

  // The grid snaps its far corner up to whole voxels; this marks the voxels that reach beyond
  // the declared world corner (the walls, floor and ceiling there), so the occupied cubes cover
  // the outside of the declared world too.
  void close_beyond(const Eigen::Vector3d& declared_max_m);

  // Exact distance from p to the nearest occupied voxel cube or the world box's walls, looked
  // for within radius_m (radius_m when nothing is closer); 0 when p is inside an occupied
  // cube or outside the world. Costs (2 radius / resolution + 1)^3 voxel tests.
  double occupied_distance(const Eigen::Vector3d& p_m, double radius_m) const noexcept;

  const Eigen::Vector3d& min_m() const noexcept { return min_m_; }
  Eigen::Vector3d max_m() const noexcept { return max_m_; }
  double resolution_m() const noexcept { return res_; }
  const Eigen::Vector3i& size() const noexcept { return size_; }
  std::int64_t num_voxels() const noexcept { return static_cast<std::int64_t>(occ_.size()); }

  bool in_bounds(const Eigen::Vector3i& idx) const noexcept;
  bool inside_world(const Eigen::Vector3d& p_m) const noexcept;  // within [min, max]
  Eigen::Vector3i index_of(const Eigen::Vector3d& p_m) const noexcept;  // floor, may be out of bounds
  Eigen::Vector3d center_of(const Eigen::Vector3i& idx) const noexcept;
  std::int64_t linear(const Eigen::Vector3i& idx) const noexcept {  // x fastest
    return idx.x() + static_cast<std::int64_t>(size_.x()) * (idx.y() + static_cast<std::int64_t>(size_.y()) * idx.z());
  }

  bool occupied(const Eigen::Vector3i& idx) const noexcept;  // out of bounds = occupied
  bool occupied_at(const Eigen::Vector3d& p_m) const noexcept { return occupied(index_of(p_m)); }
  void set_occupied(const Eigen::Vector3i& idx, bool occ) noexcept;
  // Raw occupancy, one byte per voxel (non-zero = occupied), ordered as linear().
  const std::uint8_t* data() const noexcept { return occ_.data(); }

 private:
  Eigen::Vector3d min_m_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d max_m_ = Eigen::Vector3d::Zero();
  double res_ = 0.1;
  Eigen::Vector3i size_ = Eigen::Vector3i::Zero();
  std::vector<std::uint8_t> occ_;
};

}  // namespace apace

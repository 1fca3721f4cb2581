#pragma once
// Small scenes and camera poses for the renderer, VO and evaluation tests.
#include <Eigen/Geometry>
#include <cmath>
#include <string>

#include "apace/scenario/scenario.hpp"

namespace apace::testing {

// A room with bare walls and the given boxes; the D435-like camera of the paper.
inline Scenario bare_room(const Eigen::Vector3d& min_m, const Eigen::Vector3d& max_m) {
  Scenario s;
  s.name = "test_room";
  s.world_min_m = min_m;
  s.world_max_m = max_m;
  s.walls_texture = Texture::kNone;
  s.camera = CameraSpec{};
  return s;
}

inline BoxObstacle box(const Eigen::Vector3d& c, const Eigen::Vector3d& size, Texture t, double yaw = 0.0) {
  BoxObstacle b;
  b.center_m = c;
  b.size_m = size;
  b.texture = t;
  b.yaw_rad = yaw;
  return b;
}

// Body pose (FLU) at p with yaw about +z and pitch about body +y (positive nose down).
inline Eigen::Isometry3d body_pose(const Eigen::Vector3d& p, double yaw, double pitch = 0.0) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()))
                   .toRotationMatrix();
  t.translation() = p;
  return t;
}

}  // namespace apace::testing

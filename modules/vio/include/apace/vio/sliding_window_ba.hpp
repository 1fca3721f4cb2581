#pragma once
// Sliding-window bundle adjustment of the stereo VO's back end (Ceres Solver): the last
// window_keyframes keyframe poses and the landmarks they observe, refined by robust (Huber)
// reprojection costs in the left camera, plus the right camera's column where a keyframe
// matched the landmark in stereo (rectified pair: same row, baseline along +x).
//
// Fixed-lag smoothing: the oldest keyframe of the window is held constant (the gauge), and a
// keyframe leaving the window is dropped with its observations (no marginalization prior:
// the window's oldest pose carries what the dropped ones knew). Landmarks with one mono
// observation in the window cannot be placed and are held constant.
//
// The solve is bounded by max_iterations and runs on one thread, so a window gives the same
// result on every run of the same build. Not real-time code: Ceres allocates.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <limits>
#include <unordered_map>
#include <vector>

#include "apace/core/error.hpp"

namespace apace {

struct BaConfig {
  int window_keyframes = 8;    // poses in the window (>= 2)
  int max_iterations = 8;      // Levenberg-Marquardt iterations per solve
  double huber_px = 1.0;       // reprojection errors above this count linearly
  double min_depth_m = 0.2;    // observations of points nearer than this (or behind) are left out

  Status validate() const;
};

struct StereoIntrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0, baseline_m = 0;
};

struct BaObservation {
  std::int64_t landmark_id = 0;
  Eigen::Vector2d uv_left = Eigen::Vector2d::Zero();
  double u_right = std::numeric_limits<double>::quiet_NaN();  // NaN: no stereo match in this keyframe
};

struct BaSummary {
  int keyframes = 0;
  int landmarks = 0;            // landmarks optimized
  int residual_blocks = 0;
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  bool usable = false;          // Ceres reported a usable solution
  int culled = 0;               // tracks the VO dropped after the solve (not the window's business)
};

class SlidingWindowBa {
 public:
  static Result<SlidingWindowBa> create(const BaConfig& config, const StereoIntrinsics& camera);

  // Adds a keyframe (left-camera pose in the map frame) and its observations; the oldest
  // keyframe leaves the window when it is full. New landmark ids take `landmarks_world` as
  // their first estimate (ids already in the window keep theirs).
  void add_keyframe(std::int64_t keyframe_id, const Eigen::Isometry3d& T_world_cam,
                    const std::vector<BaObservation>& observations,
                    const std::unordered_map<std::int64_t, Eigen::Vector3d>& landmarks_world);
  BaSummary solve();
  void clear();

  // Current estimates; false when the id is not in the window.
  bool keyframe_pose(std::int64_t keyframe_id, Eigen::Isometry3d* T_world_cam) const;
  bool landmark(std::int64_t landmark_id, Eigen::Vector3d* p_world) const;
  const std::unordered_map<std::int64_t, Eigen::Vector3d>& landmarks() const noexcept { return landmarks_; }
  int keyframes() const noexcept { return static_cast<int>(window_.size()); }

 private:
  struct Keyframe {
    std::int64_t id;
    Eigen::Quaterniond q_cw;  // world -> camera
    Eigen::Vector3d t_cw;
    std::vector<BaObservation> observations;
  };
  SlidingWindowBa() = default;
  void drop_unobserved_landmarks();

  BaConfig config_;
  StereoIntrinsics camera_;
  std::deque<Keyframe> window_;
  std::unordered_map<std::int64_t, Eigen::Vector3d> landmarks_;
};

}  // namespace apace

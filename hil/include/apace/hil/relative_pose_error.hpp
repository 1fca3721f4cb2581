#pragma once
// Relative pose error (the KITTI / EuRoC drift convention): for every frame i, the first frame
// j at least L metres of true path later; the error of the estimated relative translation
// (expressed in the estimate's body frame at i) against the true one (in the true body frame
// at i), divided by the true path length from i to j. Mean over all such segments.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace apace {

struct PoseSample {
  Eigen::Isometry3d T_world_body_true = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_world_body_est = Eigen::Isometry3d::Identity();
};

struct RelativePoseError {
  double segment_m = 0.0;
  int segments = 0;              // 0: the flight is shorter than segment_m
  double mean_fraction = 0.0;    // translational error / path length (0.01 = 1 %)
  double max_fraction = 0.0;
};

RelativePoseError relative_pose_error(const std::vector<PoseSample>& samples, double segment_m);

}  // namespace apace

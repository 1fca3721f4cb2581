// Relative pose error over path-length segments (see relative_pose_error.hpp).
#include "apace/hil/relative_pose_error.hpp"

#include <algorithm>

namespace apace {

RelativePoseError relative_pose_error(const std::vector<PoseSample>& samples, double segment_m) {
  RelativePoseError out;
  out.segment_m = segment_m;
  if (samples.size() < 2 || !(segment_m > 0)) return out;
  std::vector<double> along(samples.size(), 0.0);  // true path length from the first frame
  for (std::size_t k = 1; k < samples.size(); ++k) {
    along[k] = along[k - 1] +
               (samples[k].T_world_body_true.translation() - samples[k - 1].T_world_body_true.translation()).norm();
  }
  double sum = 0.0;
  std::size_t j = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    j = std::max(j, i + 1);
    while (j < samples.size() && along[j] - along[i] < segment_m) ++j;
    if (j >= samples.size()) break;
    const Eigen::Vector3d d_true = samples[i].T_world_body_true.inverse() * samples[j].T_world_body_true.translation();
    const Eigen::Vector3d d_est = samples[i].T_world_body_est.inverse() * samples[j].T_world_body_est.translation();
    const double f = (d_est - d_true).norm() / (along[j] - along[i]);
    sum += f;
    out.max_fraction = std::max(out.max_fraction, f);
    ++out.segments;
  }
  if (out.segments > 0) out.mean_fraction = sum / out.segments;
  return out;
}

}  // namespace apace

#include "apace/planner/perception_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "apace/visibility/camera_axes.hpp"
#include "apace/visibility/angles.hpp"
#include "apace/visibility/frustum.hpp"

namespace apace {

PerceptionMetrics measure_perception(const Trajectory& traj, std::span<const Eigen::Vector3d> features,
                                     const CameraModel& camera, const LineOfSight* line_of_sight) {
  PerceptionMetrics m;
  if (traj.position.empty() || !(camera.rate_hz > 0.0)) return m;
  const double duration = traj.duration_s();
  const double frame_dt = 1.0 / camera.rate_hz;
  m.frames = static_cast<int>(std::floor(duration / frame_dt + 1e-9)) + 1;
  struct Frame {
    Eigen::Vector3d p;
    CameraAxes axes;
  };
  const auto frame_at = [&](int k) {
    const double t = std::min(duration, k * frame_dt);
    const double yaw = traj.yaw.empty() ? 0.0 : traj.yaw.position(t)[0];
    return Frame{traj.position.position(t), camera_axes(thrust_axis(traj.position.acceleration(t)), yaw)};
  };
  const auto seen = [&](const Frame& fr, const Eigen::Vector3d& f) {
    return in_frustum(fr.axes, fr.p, f, camera.hfov_rad, camera.vfov_rad, camera.depth_m) &&
           (line_of_sight == nullptr || line_of_sight->clear(fr.p, f));
  };
  std::vector<std::uint8_t> seen_prev(features.size()), seen_now(features.size());
  Frame prev = frame_at(0);
  for (size_t j = 0; j < features.size(); ++j) {
    seen_prev[j] = seen(prev, features[j]);
  }
  m.min_covisible_features = m.frames > 1 ? std::numeric_limits<int>::max() : 0;
  double sum = 0.0;
  for (int k = 1; k < m.frames; ++k) {
    const Frame now = frame_at(k);
    int covisible = 0;
    for (size_t j = 0; j < features.size(); ++j) {
      seen_now[j] = seen(now, features[j]);
      if (!(seen_now[j] && seen_prev[j])) continue;
      ++covisible;
      const double rho = parallax_angle(prev.p, now.p, features[j], nullptr, nullptr);
      m.max_parallax_deg = std::max(m.max_parallax_deg, rho * 180.0 / M_PI);
    }
    m.covisible_per_pair.push_back(covisible);
    m.min_covisible_features = std::min(m.min_covisible_features, covisible);
    sum += covisible;
    std::swap(seen_prev, seen_now);
    prev = now;
  }
  m.mean_covisible_features = m.frames > 1 ? sum / (m.frames - 1) : 0.0;
  return m;
}

}  // namespace apace

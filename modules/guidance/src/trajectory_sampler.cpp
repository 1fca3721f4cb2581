#include "apace/guidance/trajectory_sampler.hpp"

#include <algorithm>
#include <cmath>

#include "apace/bspline/uniform_bspline.hpp"

namespace apace::guidance {

double trajectory_duration_s(const TrajectoryView& m) noexcept {
  if (m.num_position_points < 4) return 0.0;
  return static_cast<double>(m.num_position_points - 3) * m.knot_span_s;
}

TrajectorySample sample_trajectory_at(const TrajectoryView& m, double t_s) noexcept {
  TrajectorySample s;
  const double duration = trajectory_duration_s(m);
  const int segments = static_cast<int>(m.num_position_points) - 3;
  if (segments < 1) return s;
  s.finished = t_s > duration;
  s.t_s = std::clamp(t_s, 0.0, duration);
  const double dt = m.knot_span_s;
  const SplineSegment seg = locate_segment(s.t_s, dt, segments);
  const double inv_dt[3] = {1.0, 1.0 / dt, 1.0 / (dt * dt)};
  for (int order = 0; order < 3; ++order) {
    const Eigen::Vector4d w = basis_weights(seg.u, order);
    double out[3] = {0, 0, 0};
    for (int i = 0; i < 4; ++i)
      for (int d = 0; d < 3; ++d) out[d] += w[i] * m.position_m[3 * (seg.k + i) + d];
    double* dst = order == 0 ? s.position_m : order == 1 ? s.velocity_mps : s.acceleration_mps2;
    for (int d = 0; d < 3; ++d) dst[d] = out[d] * inv_dt[order];
  }
  if (m.num_yaw_points == m.num_position_points) {
    s.has_yaw = true;
    const Eigen::Vector4d w0 = basis_weights(seg.u, 0);
    const Eigen::Vector4d w1 = basis_weights(seg.u, 1);
    double y = 0, yr = 0;
    for (int i = 0; i < 4; ++i) {
      y += w0[i] * m.yaw_rad[seg.k + i];
      yr += w1[i] * m.yaw_rad[seg.k + i];
    }
    s.yaw_rad = y;
    s.yaw_rate_radps = yr / dt;
  }
  if (s.finished) {
    for (int d = 0; d < 3; ++d) s.velocity_mps[d] = s.acceleration_mps2[d] = 0.0;
    s.yaw_rate_radps = 0.0;
  }
  return s;
}

TrajectorySample sample_trajectory(const TrajectoryView& m, std::uint64_t now_ns) noexcept {
  const double t_s = now_ns >= m.start_time_ns ? static_cast<double>(now_ns - m.start_time_ns) * 1e-9
                                               : -static_cast<double>(m.start_time_ns - now_ns) * 1e-9;
  return sample_trajectory_at(m, t_s);
}

bool is_finite(const TrajectorySample& s) noexcept {
  bool ok = std::isfinite(s.yaw_rad) && std::isfinite(s.yaw_rate_radps);
  for (int d = 0; d < 3; ++d)
    ok = ok && std::isfinite(s.position_m[d]) && std::isfinite(s.velocity_mps[d]) && std::isfinite(s.acceleration_mps2[d]);
  return ok;
}

}  // namespace apace::guidance

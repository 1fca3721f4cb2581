#include "apace/planner/trajectory.hpp"

#include <algorithm>
#include <cmath>

namespace apace {

TrajectoryMetrics measure_trajectory(const Trajectory& traj, const Esdf& esdf, double sample_dt_s,
                                     double required_clearance_m) {
  return measure_trajectory(traj, esdf, sample_dt_s, ClearanceRequirement::everywhere(required_clearance_m));
}

TrajectoryMetrics measure_trajectory(const Trajectory& traj, const Esdf& esdf, double sample_dt_s,
                                     const ClearanceRequirement& requirement) {
  TrajectoryMetrics m;
  if (traj.position.empty()) {
    m.finite = false;
    return m;
  }
  const double duration = traj.position.duration();
  const bool has_yaw = !traj.yaw.empty();
  m.duration_s = duration;
  m.min_clearance_m = std::numeric_limits<double>::infinity();
  m.min_esdf_m = std::numeric_limits<double>::infinity();
  m.min_clearance_margin_m = std::numeric_limits<double>::infinity();
  const int steps = std::max(1, static_cast<int>(std::ceil(duration / sample_dt_s)));
  const auto clearance_sample = [&](const Eigen::Vector3d& q) {
    const double d = esdf.distance(q);
    const double required = requirement.at(q);
    const double certified = esdf.certify(q, d, required + kClearanceSlackM);
    m.min_esdf_m = std::min(m.min_esdf_m, d);
    m.min_clearance_m = std::min(m.min_clearance_m, certified);
    m.min_clearance_margin_m = std::min(m.min_clearance_margin_m, certified - required);
  };
  Eigen::Vector3d prev = traj.position.position(0.0);
  double prev_t = 0.0;
  for (int i = 0; i <= steps; ++i) {
    const double t = std::min(duration, i * sample_dt_s);
    const Eigen::Vector3d p = traj.position.position(t);
    // Clearance between the limit samples, where they lie more than a clearance step apart.
    const double chord = p.allFinite() && prev.allFinite() ? (p - prev).norm() : 0.0;
    const int sub = static_cast<int>(std::min(10000.0, std::ceil(chord / kClearanceStepM)));
    for (int k = 1; k < sub; ++k) clearance_sample(traj.position.position(prev_t + (t - prev_t) * k / sub));
    prev_t = t;
    const Eigen::Vector3d v = traj.position.velocity(t);
    const Eigen::Vector3d a = traj.position.acceleration(t);
    if (!p.allFinite() || !v.allFinite() || !a.allFinite()) m.finite = false;
    m.length_m += (p - prev).norm();
    prev = p;
    clearance_sample(p);
    m.max_speed_mps = std::max(m.max_speed_mps, v.norm());
    m.max_acc_mps2 = std::max(m.max_acc_mps2, a.norm());
    if (has_yaw) {
      const double yaw = traj.yaw.position(t)[0];
      const double rate = traj.yaw.velocity(t)[0];
      if (!std::isfinite(yaw) || !std::isfinite(rate)) m.finite = false;
      m.max_yaw_rate_radps = std::max(m.max_yaw_rate_radps, std::abs(rate));
    }
  }
  if (!std::isfinite(m.min_clearance_m) || !std::isfinite(m.min_clearance_margin_m)) m.finite = false;
  return m;
}

}  // namespace apace

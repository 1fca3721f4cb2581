#include "apace/validation/exact_validation.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace apace {
namespace {

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(3);
  os << v;
  return os.str();
}

// Clearance along the position spline, sampled so consecutive points are at most step_m apart
// (the distance field is 1-Lipschitz, so the true minimum is within step_m / 2 of the figure).
void measure_clearance(const PositionSpline& pos, const ExactGeometry& geometry, double step_m, double v_bound_mps,
                       ExactValidation& out) {
  const double duration = pos.duration();
  const double dt = std::max(1e-5, step_m / std::max(v_bound_mps, 0.1));
  const int steps = std::max(1, static_cast<int>(std::ceil(duration / dt)));
  out.min_clearance_exact_m = std::numeric_limits<double>::infinity();
  int nearest = -1;
  for (int i = 0; i <= steps; ++i) {
    const double t = std::min(duration, i * dt);
    const Eigen::Vector3d p = pos.position(t);
    if (!p.allFinite()) {
      out.finite = false;
      continue;
    }
    const NearestObstacle n = geometry.nearest(p);
    if (n.distance_m < out.min_clearance_exact_m) {
      out.min_clearance_exact_m = n.distance_m;
      out.min_clearance_time_s = t;
      out.min_clearance_point_m = p;
      nearest = n.obstacle;
    }
  }
  out.nearest_obstacle = geometry.obstacle_name(nearest);
}

void measure_limits(const Trajectory& traj, double sample_dt_s, ExactValidation& out) {
  const double duration = traj.position.duration();
  const int steps = std::max(1, static_cast<int>(std::ceil(duration / sample_dt_s)));
  const bool has_yaw = !traj.yaw.empty();
  for (int i = 0; i <= steps; ++i) {
    const double t = std::min(duration, i * sample_dt_s);
    const Eigen::Vector3d v = traj.position.velocity(t);
    const Eigen::Vector3d a = traj.position.acceleration(t);
    if (!v.allFinite() || !a.allFinite()) out.finite = false;
    out.max_speed_mps = std::max(out.max_speed_mps, v.norm());
    out.max_acc_mps2 = std::max(out.max_acc_mps2, a.norm());
    if (has_yaw) {
      const double yaw = traj.yaw.position(t)[0];
      const double rate = traj.yaw.velocity(t)[0];
      if (!std::isfinite(yaw) || !std::isfinite(rate)) out.finite = false;
      out.max_yaw_rate_radps = std::max(out.max_yaw_rate_radps, std::abs(rate));
    }
  }
}

}  // namespace

ExactLimits exact_limits(const PlannerConfig& config, const Scenario& scenario) {
  ExactLimits l;
  l.min_clearance_m = config.validation.min_clearance_m;
  l.v_max_mps = scenario.v_max_mps;
  l.a_max_mps2 = scenario.a_max_mps2;
  l.yaw_rate_max_radps = scenario.yaw_rate_max_radps;
  l.limit_tolerance = config.validation.limit_tolerance;
  l.sample_dt_s = config.validation.sample_dt_s;
  return l;
}

ExactValidation validate_exact(const Trajectory& traj, const ExactGeometry& geometry, const ExactLimits& limits,
                               const PlanRequest& request) {
  ExactValidation out;
  const double near = std::min(geometry.distance(request.start.position_m), geometry.distance(request.goal_m));
  out.required_clearance_m = std::min(limits.min_clearance_m, 0.9 * near);
  if (traj.position.empty()) {
    out.finite = false;
    out.violations.push_back("no trajectory");
    return out;
  }
  const double tol = 1.0 + limits.limit_tolerance;
  measure_limits(traj, limits.sample_dt_s, out);
  measure_clearance(traj.position, geometry, limits.clearance_step_m, std::max(out.max_speed_mps, limits.v_max_mps * tol),
                    out);
  if (!out.finite) out.violations.push_back("non-finite values along the trajectory");
  if (traj.yaw.empty()) out.violations.push_back("no yaw trajectory");
  if (out.min_clearance_exact_m < out.required_clearance_m) {
    const Eigen::Vector3d& p = out.min_clearance_point_m;
    out.violations.push_back("clearance " + fmt(out.min_clearance_exact_m) + " m < " + fmt(out.required_clearance_m) +
                             " m at t=" + fmt(out.min_clearance_time_s) + " s [" + fmt(p.x()) + ", " + fmt(p.y()) +
                             ", " + fmt(p.z()) + "] near " + out.nearest_obstacle);
  }
  if (out.max_speed_mps > limits.v_max_mps * tol) {
    out.violations.push_back("speed " + fmt(out.max_speed_mps) + " m/s > " + fmt(limits.v_max_mps) + " m/s");
  }
  if (out.max_acc_mps2 > limits.a_max_mps2 * tol) {
    out.violations.push_back("acceleration " + fmt(out.max_acc_mps2) + " m/s^2 > " + fmt(limits.a_max_mps2) + " m/s^2");
  }
  if (out.max_yaw_rate_radps > limits.yaw_rate_max_radps * tol) {
    out.violations.push_back("yaw rate " + fmt(out.max_yaw_rate_radps) + " rad/s > " + fmt(limits.yaw_rate_max_radps) +
                             " rad/s");
  }
  out.valid = out.violations.empty();
  return out;
}

}  // namespace apace

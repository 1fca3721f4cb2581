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

// Clearance along the position spline, sampled so consecutive points are at most step_m apart;
// intervals around samples within step_m / 2 of the requirement are sampled again 40 times
// finer (the distance field is 1-Lipschitz, and the requirement too, so elsewhere the true
// margin cannot fall below 0).
void measure_clearance(const PositionSpline& pos, const ExactGeometry& geometry, const ClearanceRequirement& required,
                       double step_m, double v_bound_mps, ExactValidation& out) {
  const double duration = pos.duration();
  const double dt = std::max(1e-5, step_m / std::max(v_bound_mps, 0.1));
  const int steps = std::max(1, static_cast<int>(std::ceil(duration / dt)));
  out.min_clearance_exact_m = std::numeric_limits<double>::infinity();
  out.min_clearance_margin_m = std::numeric_limits<double>::infinity();
  int nearest = -1;
  const auto sample = [&](double t) {
    const Eigen::Vector3d p = pos.position(t);
    if (!p.allFinite()) {
      out.finite = false;
      return std::numeric_limits<double>::infinity();
    }
    const NearestObstacle n = geometry.nearest(p);
    const double margin = n.distance_m - required.at(p);
    out.min_clearance_exact_m = std::min(out.min_clearance_exact_m, n.distance_m);
    if (margin < out.min_clearance_margin_m) {
      out.min_clearance_margin_m = margin;
      out.min_clearance_time_s = t;
      out.min_clearance_point_m = p;
      nearest = n.obstacle;
    }
    return margin;
  };
  for (int i = 0; i <= steps; ++i) {
    const double t = std::min(duration, i * dt);
    if (sample(t) >= step_m) continue;  // the margin moves at most 2 x the path's length
    for (int k = -39; k < 40; ++k) sample(std::clamp(t + dt * k / 40.0, 0.0, duration));
  }
  out.nearest_obstacle = geometry.obstacle_name(nearest);
}

// The start state and the goal at rest, as the request asks.
void check_ends(const Trajectory& traj, const PlanRequest& request, ExactValidation& out) {
  const PositionSpline& pos = traj.position;
  const double end = pos.duration();
  const StartState& s = request.start;
  if ((pos.position(0.0) - s.position_m).norm() > 1e-3 || (pos.velocity(0.0) - s.velocity_mps).norm() > 1e-2 ||
      (pos.acceleration(0.0) - s.acceleration_mps2).norm() > 5e-2) {
    out.violations.push_back("does not begin in the requested start state (position " +
                             fmt((pos.position(0.0) - s.position_m).norm()) + " m, velocity " +
                             fmt((pos.velocity(0.0) - s.velocity_mps).norm()) + " m/s off)");
  }
  if ((pos.position(end) - request.goal_m).norm() > 1e-2 || pos.velocity(end).norm() > 1e-2) {
    out.violations.push_back("does not end at the goal at rest (" + fmt((pos.position(end) - request.goal_m).norm()) +
                             " m off, " + fmt(pos.velocity(end).norm()) + " m/s)");
  }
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
  l.map_resolution_m = scenario.resolution_m;
  return l;
}

ExactValidation validate_exact(const Trajectory& traj, const ExactGeometry& geometry, const ExactLimits& limits,
                               const PlanRequest& request) {
  ExactValidation out;
  const auto floor_at = [&](const Eigen::Vector3d& p) {
    return 0.9 * std::max(0.0, geometry.distance(p) - std::sqrt(3.0) * limits.map_resolution_m);
  };
  const ClearanceRequirement required =
      ClearanceRequirement::around(limits.min_clearance_m, request.start.position_m, floor_at(request.start.position_m),
                                   request.goal_m, floor_at(request.goal_m));
  out.required_clearance_m = required.lowest();
  if (traj.position.empty()) {
    out.finite = false;
    out.violations.push_back("no trajectory");
    return out;
  }
  const double tol = 1.0 + limits.limit_tolerance;
  measure_limits(traj, limits.sample_dt_s, out);
  measure_clearance(traj.position, geometry, required, limits.clearance_step_m,
                    std::max(out.max_speed_mps, limits.v_max_mps * tol), out);
  if (!out.finite) out.violations.push_back("non-finite values along the trajectory");
  check_ends(traj, request, out);
  if (traj.yaw.empty()) out.violations.push_back("no yaw trajectory");
  if (out.min_clearance_margin_m < 0.0) {
    const Eigen::Vector3d& p = out.min_clearance_point_m;
    const double need = required.at(p);
    out.violations.push_back("clearance " + fmt(need + out.min_clearance_margin_m) + " m < " + fmt(need) +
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

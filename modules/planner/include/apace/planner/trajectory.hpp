#pragma once
// A planned trajectory: position and yaw B-splines on the same knots, t = 0 at the start of
// the plan; and the figures that decide whether it may be flown.
#include "apace/bspline/uniform_bspline.hpp"
#include "apace/map/clearance_requirement.hpp"
#include "apace/map/esdf.hpp"

namespace apace {

struct Trajectory {
  PositionSpline position;
  YawSpline yaw;
  double duration_s() const noexcept { return position.duration(); }
};

struct TrajectoryMetrics {
  double length_m = 0.0;
  double duration_s = 0.0;
  // Smallest certified map distance along the curve (Esdf::certified_distance against the
  // clearance asked for), sampled at most kClearanceStepM apart: >= that clearance only if
  // the curve keeps it from every occupied voxel cube.
  double min_clearance_m = 0.0;
  double min_esdf_m = 0.0;          // smallest raw ESDF distance along the curve (same samples)
  // Smallest certified distance less the requirement at the same sample (the requirement
  // may vary near a relaxed start or goal): >= kClearanceSlackM when the clearance holds.
  double min_clearance_margin_m = 0.0;
  double max_speed_mps = 0.0;
  double max_acc_mps2 = 0.0;
  double max_yaw_rate_radps = 0.0;  // 0 when the trajectory has no yaw yet
  bool finite = true;               // no NaN/inf anywhere along it
};

// Clearance samples lie at most this far apart along the curve. Between two samples at
// distance >= r + slack from a union of convex solids (the occupied cubes) a straight chord
// comes no closer than sqrt((r + slack)^2 - step^2 / 4) >= r for slack >= step^2 / (8 r):
// kClearanceSlackM covers r >= 2 cm; the curve leaves its chord by at most a dt^2 / 8
// (0.04 mm at 3.5 m/s^2 and 10 ms). Validation adds the slack to the clearance it asks for.
inline constexpr double kClearanceStepM = 0.02;
inline constexpr double kClearanceSlackM = 0.0025;

// Samples the trajectory every sample_dt_s (and at its end); clearance is certified against
// the requirement at each sample (required_clearance_m everywhere: 0 certifies contact only).
TrajectoryMetrics measure_trajectory(const Trajectory& traj, const Esdf& esdf, double sample_dt_s,
                                     const ClearanceRequirement& requirement);
TrajectoryMetrics measure_trajectory(const Trajectory& traj, const Esdf& esdf, double sample_dt_s,
                                     double required_clearance_m = 0.0);

}  // namespace apace

#pragma once
// A planned trajectory: position and yaw B-splines on the same knots, t = 0 at the start of
// the plan; and the figures that decide whether it may be flown.
#include "apace/bspline/uniform_bspline.hpp"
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
  double max_speed_mps = 0.0;
  double max_acc_mps2 = 0.0;
  double max_yaw_rate_radps = 0.0;  // 0 when the trajectory has no yaw yet
  bool finite = true;               // no NaN/inf anywhere along it
};

// Clearance samples lie at most this far apart along the curve. Between two samples at
// distance >= r from an obstacle the curve may come closer by at most step^2 / (8 r): below
// kClearanceSlackM for r >= 0.1 m, which validation adds to the clearance it asks for.
inline constexpr double kClearanceStepM = 0.02;
inline constexpr double kClearanceSlackM = 0.0005;

// Samples the trajectory every sample_dt_s (and at its end); clearance is certified against
// required_clearance_m (0: only contact is certified).
TrajectoryMetrics measure_trajectory(const Trajectory& traj, const Esdf& esdf, double sample_dt_s,
                                     double required_clearance_m = 0.0);

}  // namespace apace

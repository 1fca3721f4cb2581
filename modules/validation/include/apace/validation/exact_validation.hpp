#pragma once
// Judges a planned trajectory against the scenario's exact geometry (the yawed boxes and the
// world's walls, floor and ceiling) instead of the planner's voxel ESDF, and against the
// vehicle's speed, acceleration and yaw-rate limits. Used by apace-plan, the world suite and
// the tests: a plan is valid only when it passes here.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "apace/map/clearance_requirement.hpp"
#include "apace/planner/planner.hpp"
#include "apace/planner/trajectory.hpp"
#include "apace/scenario/exact_geometry.hpp"

namespace apace {

struct ExactLimits {
  double min_clearance_m = 0.3;   // validation.min_clearance_m
  double v_max_mps = 2.0;
  double a_max_mps2 = 2.5;
  double yaw_rate_max_radps = 1.57;
  double limit_tolerance = 0.02;  // relative slack on the three limits, as the planner's validation
  double sample_dt_s = 0.01;      // limits are sampled at this period
  double clearance_step_m = 0.005;  // clearance is sampled at most this far apart along the path
  double map_resolution_m = 0.1;    // the planner's map (the scenario's resolution_m), for relaxation
};

// The limits a planner with `config` promises on `scenario`'s vehicle.
ExactLimits exact_limits(const PlannerConfig& config, const Scenario& scenario);

struct ExactValidation {
  bool valid = false;
  // The lowest clearance asked anywhere: min_clearance_m, or less near a relaxed start or goal.
  double required_clearance_m = 0.0;
  double min_clearance_exact_m = 0.0;
  // Least exact clearance less the requirement at the same point (< 0: violated), and where.
  double min_clearance_margin_m = 0.0;
  double min_clearance_time_s = 0.0;
  Eigen::Vector3d min_clearance_point_m = Eigen::Vector3d::Zero();
  std::string nearest_obstacle;       // at the point of least margin
  double max_speed_mps = 0.0, max_acc_mps2 = 0.0, max_yaw_rate_radps = 0.0;
  bool finite = true;
  std::vector<std::string> violations;  // one line each, empty when valid
};

// A start or goal closer to an obstacle than min_clearance_m relaxes the required clearance
// near it (a replan near a wall must be able to leave), as the planner does on its map: to
// 0.9 x the distance less the map's worst error (sqrt(3) x resolution), which is the least the
// planner's own relaxation can ask, rising a metre per metre away from the point
// (ClearanceRequirement). Samples within a step of the requirement are refined 40-fold.
// The trajectory must also begin in the requested start state and end at the goal at rest.
ExactValidation validate_exact(const Trajectory& trajectory, const ExactGeometry& geometry, const ExactLimits& limits,
                               const PlanRequest& request);

}  // namespace apace

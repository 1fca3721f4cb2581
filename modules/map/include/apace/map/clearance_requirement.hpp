#pragma once
// The clearance a plan must keep from obstacles: clearance_m everywhere, except near a start
// or a goal that is itself closer to an obstacle (a replan beside a wall). There it may fall
// to that point's floor and rises by a metre per metre of distance from the point, so it is
// relaxed only over the stretch needed to leave (or reach) the point, not along the whole
// trajectory.
#include <Eigen/Core>
#include <algorithm>
#include <limits>

namespace apace {

struct ClearanceRequirement {
  static constexpr double kNoFloor = std::numeric_limits<double>::infinity();

  double clearance_m = 0.0;
  Eigen::Vector3d start_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d goal_m = Eigen::Vector3d::Zero();
  double start_floor_m = kNoFloor;  // kNoFloor: the start does not relax the clearance
  double goal_floor_m = kNoFloor;

  static ClearanceRequirement everywhere(double clearance_m) noexcept {
    ClearanceRequirement r;
    r.clearance_m = clearance_m;
    return r;
  }
  // Relaxed around `start` and `goal` to the given distances when they are below clearance_m
  // (a floor is never negative).
  static ClearanceRequirement around(double clearance_m, const Eigen::Vector3d& start, double start_floor_m,
                                     const Eigen::Vector3d& goal, double goal_floor_m) noexcept {
    ClearanceRequirement r = everywhere(clearance_m);
    r.start_m = start;
    r.goal_m = goal;
    if (start_floor_m < clearance_m) r.start_floor_m = std::max(0.0, start_floor_m);
    if (goal_floor_m < clearance_m) r.goal_floor_m = std::max(0.0, goal_floor_m);
    return r;
  }

  double at(const Eigen::Vector3d& p) const noexcept {
    return std::min({clearance_m, start_floor_m + (p - start_m).norm(), goal_floor_m + (p - goal_m).norm()});
  }
  double lowest() const noexcept { return std::min({clearance_m, start_floor_m, goal_floor_m}); }
  bool relaxed() const noexcept { return lowest() < clearance_m; }
};

}  // namespace apace

#pragma once
// Front end (A* + initial B-spline) and stage-1 position optimization with time
// re-allocation, shared by every planner. Planners add their own cost terms (APACE's
// perception terms) before run(); the smoothness, collision and feasibility terms are always on.
#include <optional>

#include "apace/planner/planner.hpp"
#include "plan_clock.hpp"

namespace apace {

class PositionPipeline {
 public:
  Status configure(const PlanningWorld* world, const PlannerConfig& config);

  // Extra terms (owned by the caller) added after the standard ones, for this and later runs.
  Status add_extra_term(PositionCostTerm* term, double weight);

  // Fills traj->position (never NaN) and the frontend/position stage summaries. Returns
  // false with summary.status set when no valid position trajectory exists.
  // reserve_s: time kept for the stages after this one. optimize = false stops after the
  // front end (PAW keeps a perception-agnostic position trajectory from the same pipeline).
  bool run(const PlanRequest& request, const PlanClock& clock, double reserve_s, PlanSummary& summary,
           Trajectory* traj, bool optimize = true);

  // True when the position part respects clearance and limits (yaw is not looked at).
  bool position_valid(const TrajectoryMetrics& m) const;
  bool yaw_valid(const TrajectoryMetrics& m) const;
  const PlannerConfig& config() const { return config_; }
  const PlanningWorld& world() const { return *world_; }
  PositionOptimizer& optimizer() { return optimizer_; }
  // The clearance demanded of this plan (relaxed near a start or goal that is closer).
  const ClearanceRequirement& required_clearance() const { return required_; }
  std::string describe(const TrajectoryMetrics& m) const;  // for messages

 private:
  // Weight of the time term for a run freeing the span at ctrl, dt (see position.w_time).
  double time_weight(const Eigen::Matrix3Xd& ctrl, double dt) const;
  // The paper's time term on a valid trajectory: re-optimizes it with the knot span free and
  // the time term on; replaces *traj (true) only with a valid, faster result.
  bool free_span_pass(const PlanClock& clock, double reserve_s, StageSummary& stage, Trajectory* traj);
  bool run_frontend(const PlanRequest& request, const PlanClock& clock, PlanSummary& summary, Trajectory* traj);
  // The search requirement (returned; A* is relaxed to it) and the validation requirement
  // (required_) for this start and goal: relaxed near either when it is closer to obstacles
  // than the clearance, with a warning.
  ClearanceRequirement relax_clearances(const Eigen::Vector3d& start, const Eigen::Vector3d& goal,
                                        PlanSummary& summary);
  const PlanningWorld* world_ = nullptr;
  PlannerConfig config_;
  AStarSearch astar_;
  PositionOptimizer optimizer_;
  std::optional<SmoothnessCost> smoothness_;
  std::optional<CollisionCost> collision_;
  std::optional<FeasibilityCost> feasibility_;
  TimeCost time_;
  std::vector<Eigen::Vector3d> path_;
  ClearanceRequirement required_;
};

}  // namespace apace

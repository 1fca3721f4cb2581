#pragma once
// The planner interface every method (PAG, PAW, APACE) implements, its request, config and
// summary. A plan is anytime: each stage runs under an evaluation budget and a time budget
// inside the whole plan's deadline, and the planner returns the best valid trajectory it
// has, with a summary naming what ended each stage. An invalid trajectory (collision or
// limits) is never returned as ok.
#include <Eigen/Core>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "apace/core/error.hpp"
#include "apace/frontend/astar.hpp"
#include "apace/frontend/initial_trajectory.hpp"
#include "apace/optim/minimizer.hpp"
#include "apace/planner/planning_world.hpp"
#include "apace/planner/trajectory.hpp"
#include "apace/position_opt/position_optimizer.hpp"
#include "apace/yaw/paw_yaw.hpp"
#include "apace/yaw/yaw_optimizer.hpp"

namespace apace {

struct PlanRequest {
  StartState start;                 // world frame ENU
  double start_yaw_rad = 0.0;
  double start_yaw_rate_radps = 0.0;
  Eigen::Vector3d goal_m = Eigen::Vector3d::Zero();
};

// Built-in defaults; config/planner.yaml lists the same values (a test keeps them equal).
struct FrontendConfig {
  AStarConfig astar{0.4, 2'000'000, true, 1.2};     // clearance, expansion budget, heuristic weight
  InitialTrajectoryConfig initial{0.6, 0.8, 160};  // knot distance, profile, capacity
  // Without a path no later stage can run, so the search may use much of the deadline
  // (normally 3-6 ms; measured 50+ ms for a cold process on a 6x oversubscribed machine).
  double max_time_s = 0.1;
};

struct PositionStageConfig {
  double w_smooth = 1.0;
  double w_collision = 100.0;
  double w_feasibility = 50.0;
  // The paper's agility term: weight of the flight time, relative to the valid trajectory it
  // is applied to (1: its pace balances jerk against time; k asks for about k^(1/6) x its
  // pace). > 0 re-optimizes a valid result once with the knot span free (kept when valid and
  // faster); 0 keeps the front end's span.
  double w_time = 5.0;
  double clearance_m = 0.6;           // collision cost is zero beyond this distance
  int samples_per_segment = 4;
  double feasibility_margin = 0.95;   // velocity/acceleration control points held below margin * limit
  int max_reallocations = 3;          // knot-span stretches when limits are still broken
  int max_collision_boosts = 2;       // x4 collision weight retries when clearance is still broken
  int max_clearance_stretches = 2;    // then x1.3 knot-span stretches while clearance is broken
  MinimizerBudget budget{300, 0.05, 1e-5, 1e-7, 8};
};

struct PagYawConfig {
  double lookahead_s = 2.0;  // PAG yaw points at the trajectory position this much later
  YawOptimizerConfig optimizer;
};

// APACE (the paper's method): perception terms in stage 1, then yaw primitive search and
// yaw optimization with covisibility.
struct ApaceConfig {
  // The perception terms are plan means (FeatureSum::kPlanMean: divided by the mean count of
  // features within depth per knot pair), so their weights do not depend on the density. The
  // values are the former sum weights (0.05, 0.5, 0.5) times paper_room's mean count (91
  // within depth, 26 visible at the knots), checked on the world suite (docs/PERFORMANCE.md).
  double w_vc = 4.5;               // lambda_vc: vertical covisibility f_vc
  double w_para = 45.0;            // lambda_para: parallax f_para
  double a1 = 10.0;                // f_vc potential
  double a2 = 20.0;                // f_para potential
  double rho_max_deg = 10.0;       // acceptable parallax between consecutive frames
  double feature_voxel_m = 0.5;    // the planning cloud is down-sampled to one feature per voxel
  int position_max_evaluations = 150;  // stage 1 with the perception terms
  int max_features_per_pair = 64;  // K: at most this many features per knot pair, stratified
  int yaw_samples = 12;            // candidates per knot (raised so spacing <= rate * dt)
  double w_guide = 0.5;            // lambda1: pull towards the searched yaw primitives
  double w_covisibility = 13.0;    // lambda2: covisibility reward (a plan mean) in yaw optimization
  double search_max_time_s = 0.05;
  YawOptimizerConfig yaw_optimizer{1.0, 0.5, 10.0, 0.95, MinimizerBudget{40, 0.03, 1e-6, 1e-8, 8}};
};

// PAW baseline (Murali et al. 2019 as described by the APACE paper): PAG's position
// trajectory, yaw optimized for frame-to-frame covisibility with a half-space frustum model.
struct PawConfig {
  double deadline_s = 30.0;  // PAW is slow by design (seconds); it has its own deadline
  PawYawConfig optimizer;
};

struct ValidationConfig {
  double min_clearance_m = 0.3;  // a returned trajectory keeps at least this ESDF distance
  double sample_dt_s = 0.01;
  double limit_tolerance = 0.02;  // relative slack on speed, acceleration and yaw-rate limits
};

struct PlannerConfig {
  double deadline_s = 0.25;
  FrontendConfig frontend;
  PositionStageConfig position;
  PagYawConfig pag_yaw;
  ApaceConfig apace;
  PawConfig paw;
  ValidationConfig validation;
};

// What ended a stage: "converged", "max_iterations", "time_budget", "deadline", "numerical",
// "failed", "skipped", or "done" for non-iterative stages.
struct StageSummary {
  std::string name;
  bool ran = false;
  double time_s = 0.0;
  int iterations = 0;
  std::string ended_by = "skipped";
};

struct PlanSummary {
  ErrorCode status = ErrorCode::kOk;
  std::string message;                 // empty when ok
  std::vector<std::string> warnings;
  std::vector<StageSummary> stages;    // in execution order
  double planning_time_s = 0.0;
  std::string returned_stage;          // whose trajectory was returned: "position", "frontend", ...
  int time_reallocations = 0;
  CostBreakdown position_costs;        // at the returned position trajectory
  TrajectoryMetrics metrics;           // of the returned trajectory
  double yaw_search_gain = 0.0;        // APACE: total covisibility of the searched yaw path
  int planning_features = 0;           // APACE: features in the (down-sampled) planning cloud
  double mean_pair_features = 0.0;     // APACE: mean vertically visible features per knot pair
};

// The kind of a PlanSummary warning, a stable name for counting fallbacks:
// "relaxed_clearance" (start or goal near an obstacle), "frontend_trajectory" (stage 1 gave
// nothing valid), "velocity_yaw" (a perception-agnostic velocity-direction yaw was flown),
// "unoptimized_yaw" (the yaw optimization was unusable; its guide was flown), "yaw_search"
// (the yaw search failed), "empty_features", "paw_yaw" (PAW's optimizer failed), or "other".
std::string_view warning_kind(std::string_view warning) noexcept;

struct PlanResult {
  bool has_trajectory = false;
  Trajectory trajectory;
  PlanSummary summary;
  bool ok() const noexcept { return summary.status == ErrorCode::kOk && has_trajectory; }
};

// The scenario's own request: from its start (its velocity and acceleration, at rest unless given;
// its start yaw) to its goal.
PlanRequest scenario_request(const Scenario& scenario);

class Planner {
 public:
  virtual ~Planner() = default;
  virtual std::string_view name() const noexcept = 0;
  virtual PlanResult plan(const PlanRequest& request) = 0;
};

// "pag" now; "apace" and "paw" join it. The world must outlive the planner.
Result<std::unique_ptr<Planner>> make_planner(std::string_view name, const PlanningWorld& world,
                                              const PlannerConfig& config);

}  // namespace apace

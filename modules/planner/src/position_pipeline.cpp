#include "position_pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <span>
#include <sstream>

#include "apace/core/stopwatch.hpp"
#include "plan_trace.hpp"

namespace apace {

namespace {

std::string fmt_point(const Eigen::Vector3d& p) {
  std::ostringstream os;
  os.precision(3);
  os << "[" << p.x() << ", " << p.y() << ", " << p.z() << "]";
  return os.str();
}

constexpr int kCollisionTerm = 1;  // order of add_term in configure()
constexpr int kTimeTerm = 3;
constexpr int kFreeSpanShare = 3;  // the free-span pass has 1/3 of an attempt's evaluations and time
constexpr double kClearanceStretch = 1.3;  // knot-span factor of a clearance repair
constexpr double kMinAttemptS = 0.005;

std::string ended_by(const MinimizeResult& r, double budget_s, double own_limit_s) {
  if (r.reason == StopReason::kTimeBudget && own_limit_s > 0.0 && budget_s < own_limit_s) return "deadline";
  if (r.reason == StopReason::kTimeBudget && own_limit_s <= 0.0) return "deadline";
  return std::string(stop_reason_name(r.reason));
}

}  // namespace

double PositionPipeline::time_weight(const Eigen::Matrix3Xd& ctrl, double dt) const {
  // Relative to the trajectory the span is freed at: at w_time = 1 its pace balances jerk
  // (d/d log dt = -5 S) against time (d/d log dt = w T); w_time = k asks for about k^(1/6)
  // times its pace where the limits allow it. So the same value means the same trade-off at
  // 2 and at 6 m/s, over 10 or 100 m.
  const auto& pc = config_.position;
  if (!(pc.w_time > 0.0)) return 0.0;
  const double jerk =
      jerk_cost(std::span<const double>(ctrl.data(), static_cast<std::size_t>(ctrl.size())), 3, dt, nullptr);
  const double duration = static_cast<double>(ctrl.cols() - kSplineDegree) * dt;
  if (!(jerk > 0.0) || !(duration > 0.0)) return 0.0;
  return pc.w_time * 5.0 * pc.w_smooth * jerk / duration;
}

bool PositionPipeline::free_span_pass(const PlanClock& clock, double reserve_s, StageSummary& stage,
                                      Trajectory* traj) {
  const auto& pc = config_.position;
  MinimizerBudget budget = pc.budget;
  budget.max_evaluations = std::max(1, pc.budget.max_evaluations / kFreeSpanShare);
  budget.max_time_s = clock.stage_budget_s(pc.budget.max_time_s / kFreeSpanShare, reserve_s);
  if (budget.max_time_s < kMinAttemptS) return false;
  Eigen::Matrix3Xd ctrl = traj->position.control_points();
  const double dt = traj->position.dt();
  const double weight = time_weight(ctrl, dt);
  if (!(weight > 0.0)) return false;  // without a time term a free span only grows
  optimizer_.set_variable_knot_span(true);
  optimizer_.set_weight(kTimeTerm, weight);
  // The terms keep what they fixed at the start of the attempt that found this trajectory.
  const MinimizeResult r = optimizer_.optimize(ctrl, dt, budget, /*prepare_terms=*/false);
  const double span = optimizer_.optimized_dt();
  optimizer_.set_variable_knot_span(false);
  optimizer_.set_weight(kTimeTerm, 0.0);
  stage.iterations += r.evaluations;
  const Trajectory candidate{PositionSpline(ctrl, span), {}};
  const TrajectoryMetrics m = measure_trajectory(candidate, world_->esdf, config_.validation.sample_dt_s, required_);
  if (!position_valid(m) || !(candidate.position.duration() < traj->position.duration())) return false;
  traj->position = candidate.position;
  return true;
}

std::string PositionPipeline::describe(const TrajectoryMetrics& m) const {
  std::ostringstream os;
  os.precision(3);
  os << "best: clearance " << m.min_clearance_m << " m of " << required_.clearance_m
     << (required_.relaxed() ? " (relaxed near the start or goal)" : "") << ", speed " << m.max_speed_mps
     << " of " << world_->limits.v_max_mps << " m/s, acceleration " << m.max_acc_mps2 << " of "
     << world_->limits.a_max_mps2 << " m/s^2" << (m.finite ? "" : ", non-finite");
  return os.str();
}

Status PositionPipeline::configure(const PlanningWorld* world, const PlannerConfig& config) {
  if (world == nullptr) return make_error(ErrorCode::kInvalidArgument, "planner needs a world");
  world_ = world;
  config_ = config;
  astar_.configure(world->esdf, config.frontend.astar);
  if (auto s = optimizer_.configure(config.frontend.initial.max_control_points); !s) return s;
  smoothness_.emplace();
  collision_.emplace(&world->esdf, config.position.clearance_m, config.position.samples_per_segment);
  feasibility_.emplace(config.position.feasibility_margin * world->limits.v_max_mps,
                       config.position.feasibility_margin * world->limits.a_max_mps2);
  optimizer_.clear_terms();
  if (auto s = optimizer_.add_term(&*smoothness_, config.position.w_smooth); !s) return s;
  if (auto s = optimizer_.add_term(&*collision_, config.position.w_collision); !s) return s;
  if (auto s = optimizer_.add_term(&*feasibility_, config.position.w_feasibility); !s) return s;
  // Weighted per run (time_weight()): zero while the span is fixed.
  if (auto s = optimizer_.add_term(&time_, 0.0); !s) return s;
  path_.reserve(4096);
  return {};
}

Status PositionPipeline::add_extra_term(PositionCostTerm* term, double weight) {
  return optimizer_.add_term(term, weight);
}

bool PositionPipeline::position_valid(const TrajectoryMetrics& m) const {
  const double tol = 1.0 + config_.validation.limit_tolerance;
  return m.finite && m.min_clearance_margin_m >= kClearanceSlackM &&
         m.max_speed_mps <= world_->limits.v_max_mps * tol && m.max_acc_mps2 <= world_->limits.a_max_mps2 * tol;
}

bool PositionPipeline::yaw_valid(const TrajectoryMetrics& m) const {
  return m.finite && m.max_yaw_rate_radps <= world_->limits.yaw_rate_max_radps * (1.0 + config_.validation.limit_tolerance);
}

ClearanceRequirement PositionPipeline::relax_clearances(const Eigen::Vector3d& start, const Eigen::Vector3d& goal,
                                                       PlanSummary& summary) {
  // A start or goal closer to obstacles than the search clearance (a replan near a wall) is
  // still plannable: near that point the search and the validation ask only for the
  // clearance it actually has, rising a metre per metre away from it (ClearanceRequirement).
  const Esdf& esdf = world_->esdf;
  const double cs = config_.frontend.astar.clearance_m;
  const double ds = esdf.distance(start), dg = esdf.distance(goal);
  const ClearanceRequirement search = ClearanceRequirement::around(cs, start, 0.9 * ds, goal, 0.9 * dg);
  if (search.relaxed()) {
    summary.warnings.push_back("start or goal is " + std::to_string(std::min(ds, dg)) +
                               " m from obstacles, closer than the search clearance; clearance relaxed to " +
                               std::to_string(search.lowest()) + " m near it");
  }
  astar_.relax(search);
  // Validation asks for the clearance on the map's cubes (certified_distance), so a start or
  // goal relaxes it by its own certified distance.
  const double c = config_.validation.min_clearance_m;
  required_ = ClearanceRequirement::around(c, start, 0.9 * std::max(0.0, esdf.certified_distance(start, c)), goal,
                                           0.9 * std::max(0.0, esdf.certified_distance(goal, c)));
  return search;
}

bool PositionPipeline::run_frontend(const PlanRequest& request, const PlanClock& clock, PlanSummary& summary,
                                    Trajectory* traj) {
  const Stopwatch watch;
  StageSummary stage{"frontend", true, 0.0, 0, "failed"};
  trace(TraceEvent::kStageBegin, "frontend");
  const auto finish = [&](bool ok, std::string end) {
    stage.time_s = watch.elapsed_s();
    stage.ended_by = std::move(end);
    record_stage(summary, stage);
    return ok;
  };
  const Esdf& esdf = world_->esdf;
  const OccupancyGrid& grid = esdf.grid();
  const Eigen::Vector3d& start = request.start.position_m;
  const Eigen::Vector3d& goal = request.goal_m;
  if (!start.allFinite() || !request.start.velocity_mps.allFinite() || !request.start.acceleration_mps2.allFinite() ||
      !std::isfinite(request.start_yaw_rad) || !std::isfinite(request.start_yaw_rate_radps)) {
    summary.status = ErrorCode::kInvalidArgument;
    summary.message = "start state has NaN or infinite values";
    return finish(false, "failed");
  }
  if (!goal.allFinite()) {
    summary.status = ErrorCode::kInvalidArgument;
    summary.message = "goal has NaN or infinite values";
    return finish(false, "failed");
  }
  if (!grid.inside_world(start) || grid.occupied_at(start)) {
    summary.status = ErrorCode::kStartInCollision;
    summary.message = "start " + fmt_point(start) + " is " + (grid.inside_world(start) ? "inside an obstacle" : "outside the world");
    return finish(false, "failed");
  }
  if (!grid.inside_world(goal) || grid.occupied_at(goal)) {
    summary.status = ErrorCode::kGoalInCollision;
    summary.message = "goal " + fmt_point(goal) + " is " + (grid.inside_world(goal) ? "inside an obstacle" : "outside the world");
    return finish(false, "failed");
  }

  const ClearanceRequirement search = relax_clearances(start, goal, summary);

  AStarStats stats;
  const double search_time_s = clock.stage_budget_s(config_.frontend.max_time_s, 0.0);
  const Status found = astar_.search(start, goal, &path_, &stats, std::max(search_time_s, 1e-6));
  stage.iterations = static_cast<int>(std::min<std::int64_t>(stats.expansions, 1 << 30));
  if (!found) {
    summary.status = found.error().code;
    summary.message = found.error().message;
    return finish(false, "failed");
  }
  if (clock.expired()) {
    summary.status = ErrorCode::kDeadlineExceeded;
    summary.message = "deadline reached during the path search";
    return finish(false, "deadline");
  }
  path_ = shortcut_path(path_, esdf, search);
  auto initial = initial_trajectory(path_, request.start, world_->limits.v_max_mps, world_->limits.a_max_mps2,
                                    config_.frontend.initial);
  if (!initial) {
    summary.status = initial.error().code;
    summary.message = initial.error().message;
    return finish(false, "failed");
  }
  traj->position = std::move(*initial);
  return finish(true, "done");
}

bool PositionPipeline::run(const PlanRequest& request, const PlanClock& clock, double reserve_s, PlanSummary& summary,
                           Trajectory* traj, bool optimize) {
  if (!run_frontend(request, clock, summary, traj)) return false;
  const double sample_dt = config_.validation.sample_dt_s;
  const TrajectoryMetrics initial_metrics = measure_trajectory(*traj, world_->esdf, sample_dt, required_);
  const bool initial_valid = position_valid(initial_metrics);
  const PositionSpline initial = traj->position;

  StageSummary stage{"position", false, 0.0, 0, "skipped"};
  trace(TraceEvent::kStageBegin, "position");
  const Stopwatch watch;
  bool optimized_valid = false;
  TrajectoryMetrics last = initial_metrics;
  if (optimize) {
    const auto& pc = config_.position;
    Eigen::Matrix3Xd ctrl = traj->position.control_points();
    double dt = traj->position.dt();
    // Each retry fixes what the last attempt broke: limits -> stretch time (same geometry,
    // slower) and re-anchor the start; clearance -> a stiffer collision term, continuing
    // from where the last attempt ended; clearance still broken after the boosts -> stretch
    // time too (a slower flight turns tighter within the same acceleration, so it can keep
    // away from what the fast one had to cut). A valid result then gets one pass with the
    // knot span free (free_span_pass), kept when it is valid and faster.
    int collision_boosts = 0, clearance_stretches = 0;
    const int max_attempts = pc.max_reallocations + pc.max_collision_boosts + pc.max_clearance_stretches + 1;
    const auto stretch = [&](double factor) {
      dt *= factor;
      Eigen::Matrix3d head;
      start_control_points<3>(request.start.position_m, request.start.velocity_mps, request.start.acceleration_mps2,
                              dt, &head);
      ctrl.leftCols<3>() = head;
    };
    for (int attempt = 0; attempt < max_attempts; ++attempt) {
      MinimizerBudget budget = pc.budget;
      budget.max_time_s = clock.stage_budget_s(pc.budget.max_time_s, reserve_s);
      // An attempt also prepares its terms and measures its result outside the minimizer's
      // budget: not worth starting in a sliver of time.
      if (budget.max_time_s < kMinAttemptS) {
        stage.ended_by = "deadline";
        break;
      }
      stage.ran = true;
      const MinimizeResult r = optimizer_.optimize(ctrl, dt, budget);
      stage.iterations += r.evaluations;
      stage.ended_by = ended_by(r, budget.max_time_s, pc.budget.max_time_s);
      const Trajectory candidate{PositionSpline(ctrl, dt), {}};
      const TrajectoryMetrics m = measure_trajectory(candidate, world_->esdf, sample_dt, required_);
      last = m;
      if (position_valid(m)) {
        traj->position = candidate.position;
        optimized_valid = true;
        if (pc.w_time > 0.0) free_span_pass(clock, reserve_s, stage, traj);
        break;
      }
      if (!m.finite) break;
      // Broken by the same test as position_valid(); the stretch takes the square root of the
      // acceleration ratio (acceleration scales with 1/dt^2). Testing that root against the
      // tolerance let an acceleration up to (1 + tol)^2 * a_max pass as "not broken", so such
      // a plan never stretched and failed (a replan braking towards a goal just ahead).
      const double tol = 1.0 + config_.validation.limit_tolerance;
      const double speed_ratio = m.max_speed_mps / world_->limits.v_max_mps;
      const double acc_ratio = m.max_acc_mps2 / world_->limits.a_max_mps2;
      const double ratio = std::max(speed_ratio, std::sqrt(acc_ratio));
      const bool limits_broken = speed_ratio > tol || acc_ratio > tol;
      if (limits_broken && summary.time_reallocations < pc.max_reallocations) {
        stretch(std::min(ratio, 2.0) * 1.02);
        ++summary.time_reallocations;
      } else if (!limits_broken && collision_boosts < pc.max_collision_boosts) {
        optimizer_.set_weight(kCollisionTerm, optimizer_.weight(kCollisionTerm) * 4.0);
        ++collision_boosts;
      } else if (!limits_broken && clearance_stretches < pc.max_clearance_stretches) {
        stretch(kClearanceStretch);
        ++clearance_stretches;
        ++summary.time_reallocations;
      } else {
        break;
      }
    }
    optimizer_.set_weight(kCollisionTerm, pc.w_collision);
  }
  stage.time_s = watch.elapsed_s();
  record_stage(summary, stage);

  if (optimized_valid) {
    summary.returned_stage = "position";
  } else if (initial_valid) {
    traj->position = initial;
    summary.returned_stage = "frontend";
    if (optimize) summary.warnings.push_back("position optimization gave no valid trajectory (" + stage.ended_by +
                                             "); returned the front-end trajectory");
  } else {
    summary.status = clock.expired() ? ErrorCode::kDeadlineExceeded : ErrorCode::kInfeasible;
    summary.message = clock.expired() ? "deadline reached before a valid position trajectory existed"
                                      : "no position trajectory met the clearance and limits (" + describe(last) + ")";
    return false;
  }
  summary.position_costs = optimizer_.breakdown(traj->position.control_points(), traj->position.dt());
  return true;
}

}  // namespace apace

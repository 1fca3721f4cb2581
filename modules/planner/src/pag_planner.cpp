// PAG: the perception-agnostic baseline (Zhou et al. 2019). Stage 1 without perception terms;
// yaw pointing at the trajectory position lookahead_s ahead, fitted as a yaw B-spline under
// the yaw-rate limit.
#include "pag_planner.hpp"

#include "plan_stages.hpp"

namespace apace {

Status PagPlanner::configure(const PlanningWorld* world, const PlannerConfig& config) {
  config_ = config;
  if (auto s = pipeline_.configure(world, config); !s) return s;
  return yaw_.configure(config.frontend.initial.max_control_points, config.pag_yaw.optimizer);
}

PlanResult PagPlanner::plan(const PlanRequest& request) {
  PlanResult result;
  const PlanClock clock(config_.deadline_s);
  PlanSummary& summary = result.summary;
  const PlanTrace plan_trace("pag", summary);
  const double yaw_reserve = std::max(0.0, config_.pag_yaw.optimizer.budget.max_time_s);
  if (!pipeline_.run(request, clock, yaw_reserve, summary, &result.trajectory)) {
    summary.planning_time_s = clock.elapsed_s();
    return result;
  }
  fit_lookahead_yaw(request, clock, summary, &result.trajectory);
  finish_plan(pipeline_, clock, result);
  return result;
}

void PagPlanner::fit_lookahead_yaw(const PlanRequest& request, const PlanClock& clock, PlanSummary& summary,
                                   Trajectory* traj) {
  const double dt = traj->position.dt();
  const double rate_max = pipeline_.world().limits.yaw_rate_max_radps;
  guide_ = lookahead_yaw_guide(traj->position, request.start_yaw_rad, config_.pag_yaw.lookahead_s,
                               0.9 * rate_max * dt);
  const YawProblem problem{guide_, request.start_yaw_rad, request.start_yaw_rate_radps, dt, rate_max};
  run_yaw_stage(yaw_, problem, config_.pag_yaw.optimizer.budget, clock, pipeline_, "the rate-limited yaw guide",
                summary, traj);
}

}  // namespace apace

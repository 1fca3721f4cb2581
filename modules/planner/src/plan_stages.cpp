#include "plan_stages.hpp"

#include <algorithm>

#include "apace/core/stopwatch.hpp"

namespace apace {

YawSpline rate_limited_yaw_spline(std::span<const double> knot_yaw, double start_yaw_rad, double start_rate_radps,
                                  double max_step_rad, double dt) {
  const int n = std::max(static_cast<int>(knot_yaw.size()) + 2, 4);
  YawSpline::ControlPoints ctrl(1, n);
  Eigen::Matrix<double, 1, 3> head;
  const double rate = std::clamp(start_rate_radps, -max_step_rad / dt, max_step_rad / dt);
  start_control_points<1>(Eigen::Matrix<double, 1, 1>(start_yaw_rad), Eigen::Matrix<double, 1, 1>(rate),
                          Eigen::Matrix<double, 1, 1>(0.0), dt, &head);
  ctrl.leftCols<3>() = head;
  for (int i = 3; i < n; ++i) {
    const double target = knot_yaw.empty() ? start_yaw_rad : knot_yaw[static_cast<size_t>(std::min<int>(i - 1, static_cast<int>(knot_yaw.size()) - 1))];
    ctrl(0, i) = ctrl(0, i - 1) + std::clamp(target - ctrl(0, i - 1), -max_step_rad, max_step_rad);
  }
  return YawSpline(std::move(ctrl), dt);
}

void run_yaw_stage(YawOptimizer& yaw, const YawProblem& problem, MinimizerBudget budget, const PlanClock& clock,
                   const PositionPipeline& pipeline, std::string_view fallback, PlanSummary& summary,
                   Trajectory* traj) {
  const Stopwatch watch;
  StageSummary stage{"yaw", true, 0.0, 0, "failed"};
  trace(TraceEvent::kStageBegin, "yaw");
  budget.max_time_s = clock.stage_budget_s(budget.max_time_s, 0.0);
  yaw.mutable_config().budget = budget;
  bool ok = false;
  if (budget.max_time_s > 0.0) {
    if (auto r = yaw.optimize(problem, &traj->yaw)) {
      stage.iterations = r->evaluations;
      stage.ended_by = std::string(stop_reason_name(r->reason));
      ok = pipeline.yaw_valid(measure_trajectory(*traj, pipeline.world().esdf, pipeline.config().validation.sample_dt_s,
                                                 pipeline.required_clearance()));
    }
  } else {
    stage.ran = false;
    stage.ended_by = "deadline";
  }
  if (!ok) {
    traj->yaw = rate_limited_yaw_spline(problem.guide_rad, problem.start_yaw_rad, problem.start_yaw_rate_radps,
                                        problem.yaw_rate_max_radps * problem.dt, problem.dt);
    summary.warnings.push_back("yaw optimization not usable (" + stage.ended_by + "); flying " + std::string(fallback));
  }
  stage.time_s = watch.elapsed_s();
  record_stage(summary, stage);
}

void finish_plan(const PositionPipeline& pipeline, const PlanClock& clock, PlanResult& result) {
  PlanSummary& summary = result.summary;
  summary.metrics = measure_trajectory(result.trajectory, pipeline.world().esdf, pipeline.config().validation.sample_dt_s,
                                       pipeline.required_clearance());
  result.has_trajectory = pipeline.position_valid(summary.metrics) && pipeline.yaw_valid(summary.metrics);
  if (!result.has_trajectory) {
    summary.status = ErrorCode::kInfeasible;
    summary.message = "final trajectory failed validation (" + pipeline.describe(summary.metrics) + ")";
  }
  summary.planning_time_s = clock.elapsed_s();
}

}  // namespace apace

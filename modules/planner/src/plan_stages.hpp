#pragma once
// Stage steps every planner shares: the yaw optimization stage with its fallback, the
// rate-limited yaw spline used as that fallback, and the final validation of a plan.
#include <span>
#include <string_view>

#include "apace/planner/planner.hpp"
#include "plan_clock.hpp"
#include "plan_trace.hpp"
#include "position_pipeline.hpp"

namespace apace {

// A yaw spline whose knots follow `knot_yaw` as closely as max_step_rad per knot span allows,
// starting exactly at (start_yaw, start_rate) with zero yaw acceleration. Every rate control
// point is within max_step_rad / dt (after the start), so the curve's rate is too.
YawSpline rate_limited_yaw_spline(std::span<const double> knot_yaw, double start_yaw_rad, double start_rate_radps,
                                  double max_step_rad, double dt);

// Runs `yaw` on `problem` within the clock (stage name "yaw"); when it fails, runs out of
// time before starting, or breaks the yaw-rate limit, flies rate_limited_yaw_spline of the
// problem's guide instead and says so (naming `fallback` in the warning).
void run_yaw_stage(YawOptimizer& yaw, const YawProblem& problem, MinimizerBudget budget, const PlanClock& clock,
                   const PositionPipeline& pipeline, std::string_view fallback, PlanSummary& summary,
                   Trajectory* traj);

// Final figures, validity (never ok when collision or limits are broken) and plan time.
void finish_plan(const PositionPipeline& pipeline, const PlanClock& clock, PlanResult& result);

}  // namespace apace

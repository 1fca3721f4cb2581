#include "paw_planner.hpp"

#include <algorithm>

#include "apace/core/stopwatch.hpp"
#include "plan_stages.hpp"
#include "planning_cloud.hpp"

namespace apace {

Status PawPlanner::configure(const PlanningWorld* world, const PlannerConfig& config) {
  if (world == nullptr) return make_error(ErrorCode::kInvalidArgument, "planner needs a world");
  world_ = world;
  config_ = config;
  config_.deadline_s = config.paw.deadline_s;
  if (auto s = pipeline_.configure(world, config_); !s) return s;
  auto cloud = build_planning_cloud(*world, config);
  if (!cloud) return Unexpected<Error>{cloud.error()};
  cloud_ = std::move(*cloud);
  PawYawConfig yc = config.paw.optimizer;
  yc.fov.hfov_rad = world->camera.hfov_rad;
  yc.fov.vfov_rad = world->camera.vfov_rad;
  yc.fov.max_depth_m = world->camera.depth_m;
  yc.camera_rate_hz = world->camera.rate_hz;
  return yaw_.configure(config.frontend.initial.max_control_points, yc);
}

PlanResult PawPlanner::plan(const PlanRequest& request) {
  PlanResult result;
  const PlanClock clock(config_.deadline_s);
  PlanSummary& summary = result.summary;
  const PlanTrace plan_trace("paw", summary);
  if (!pipeline_.run(request, clock, 0.0, summary, &result.trajectory)) {
    summary.planning_time_s = clock.elapsed_s();
    return result;
  }
  summary.planning_features = static_cast<int>(cloud_.size());
  const Stopwatch watch;
  StageSummary stage{"yaw", true, 0.0, 0, "failed"};
  trace(TraceEvent::kStageBegin, "yaw");
  const PawYawProblem problem{&result.trajectory.position, cloud_.points(), request.start_yaw_rad,
                              request.start_yaw_rate_radps, world_->limits.yaw_rate_max_radps};
  MinimizerBudget budget = config_.paw.optimizer.budget;
  budget.max_time_s = clock.stage_budget_s(budget.max_time_s, 0.0);
  yaw_.mutable_config().budget = budget;
  bool ok = false;
  if (auto r = yaw_.optimize(problem, &result.trajectory.yaw); r) {
    stage.iterations = r->minimizer.evaluations;
    stage.ended_by = std::string(stop_reason_name(r->minimizer.reason));
    ok = pipeline_.yaw_valid(measure_trajectory(result.trajectory, world_->esdf, config_.validation.sample_dt_s,
                                                pipeline_.required_clearance()));
  } else {
    summary.warnings.push_back("PAW yaw: " + r.error().message);
  }
  if (!ok) {
    const double dt = result.trajectory.position.dt();
    const auto guide = velocity_yaw_guide(result.trajectory.position, request.start_yaw_rad,
                                          0.9 * world_->limits.yaw_rate_max_radps * dt);
    result.trajectory.yaw = rate_limited_yaw_spline(guide, request.start_yaw_rad, request.start_yaw_rate_radps,
                                                    world_->limits.yaw_rate_max_radps * dt, dt);
    summary.warnings.push_back("PAW yaw not usable (" + stage.ended_by + "); flying the velocity-direction yaw");
  }
  stage.time_s = watch.elapsed_s();
  record_stage(summary, stage);

  finish_plan(pipeline_, clock, result);
  return result;
}

}  // namespace apace

#include "apace_planner.hpp"

#include <algorithm>
#include <cmath>

#include "apace/core/stopwatch.hpp"
#include "apace/visibility/camera_axes.hpp"
#include "plan_stages.hpp"
#include "planning_cloud.hpp"

namespace apace {

Status ApacePlanner::configure(const PlanningWorld* world, const PlannerConfig& config) {
  if (world == nullptr) return make_error(ErrorCode::kInvalidArgument, "planner needs a world");
  world_ = world;
  config_ = config;
  const ApaceConfig& ac = config.apace;
  params_ = VisibilityParams::from_fov(world->camera.hfov_rad, world->camera.vfov_rad, world->camera.depth_m);
  auto cloud = build_planning_cloud(*world, config);
  if (!cloud) return Unexpected<Error>{cloud.error()};
  cloud_ = std::move(*cloud);

  PlannerConfig stage1 = config;
  stage1.position.budget.max_evaluations = ac.position_max_evaluations;
  if (auto s = pipeline_.configure(world, stage1); !s) return s;
  const int max_ctrl = config.frontend.initial.max_control_points;
  PerceptionCostConfig pc;
  pc.a1 = ac.a1;
  pc.a2 = ac.a2;
  pc.camera_rate_hz = world->camera.rate_hz;
  pc.rho_max_rad = ac.rho_max_deg * M_PI / 180.0;
  pc.max_knots = max_ctrl;
  pc.max_features_per_pair = ac.max_features_per_pair;
  pc.sum = FeatureSum::kPlanMean;  // density invariant (pair_feature_sets.hpp)
  line_of_sight_.emplace(&world->esdf.grid());
  const LineOfSight* los = &*line_of_sight_;
  vc_.emplace();
  para_.emplace();
  if (auto s = vc_->configure(&cloud_, params_, pc, los); !s) return s;
  if (auto s = para_->configure(&cloud_, params_, pc, los); !s) return s;
  if (auto s = pipeline_.add_extra_term(&*vc_, ac.w_vc); !s) return s;
  if (auto s = pipeline_.add_extra_term(&*para_, ac.w_para); !s) return s;

  if (auto s = knots_.configure(&cloud_, params_, max_ctrl, ac.max_features_per_pair, los); !s) return s;
  if (auto s = covisibility_.configure(&knots_); !s) return s;
  // The search raises the candidate count until neighbours are one knot span's turn apart;
  // the knot span is only known per plan, so size for a generous maximum.
  const int max_candidates = std::max(ac.yaw_samples, 72) + 1;  // down to 5 deg spacing
  YawSearchConfig search_config;
  search_config.num_samples = ac.yaw_samples;
  if (auto s = search_.configure(max_ctrl, max_candidates, search_config); !s) return s;
  v_now_.setZero(ac.max_features_per_pair, max_candidates);
  v_next_.setZero(ac.max_features_per_pair, max_candidates);
  v_scratch_.setZero(ac.max_features_per_pair, max_candidates);
  cand_n2_.setZero(3, max_candidates);
  cand_n3_.setZero(3, max_candidates);
  YawOptimizerConfig yc = ac.yaw_optimizer;
  yc.w_guide = ac.w_guide;
  if (auto s = yaw_.configure(max_ctrl, yc); !s) return s;
  yaw_.set_extra_term(&covisibility_, ac.w_covisibility);
  guide_.reserve(static_cast<size_t>(max_ctrl));
  return {};
}

PlanResult ApacePlanner::plan(const PlanRequest& request) {
  PlanResult result;
  const PlanClock clock(config_.deadline_s);
  PlanSummary& summary = result.summary;
  const PlanTrace plan_trace("apace", summary);
  if (cloud_.empty()) summary.warnings.push_back("empty feature cloud: perception terms have nothing to see");
  // Kept for the yaw stages: their whole budgets (the search stage also builds the knots'
  // feature sets, and a late, starved search falls back to a perception-agnostic yaw).
  const double reserve = std::max(0.0, config_.apace.search_max_time_s) +
                         std::max(0.0, config_.apace.yaw_optimizer.budget.max_time_s);
  if (!pipeline_.run(request, clock, reserve, summary, &result.trajectory)) {
    summary.planning_time_s = clock.elapsed_s();
    return result;
  }
  summary.planning_features = static_cast<int>(cloud_.size());
  if (!search_yaw(request, clock, summary, result.trajectory)) {
    // No searched primitives: fall back to the velocity-direction guide (PAG's).
    const double rate = world_->limits.yaw_rate_max_radps;
    guide_ = lookahead_yaw_guide(result.trajectory.position, request.start_yaw_rad, config_.pag_yaw.lookahead_s,
                                 0.9 * rate * result.trajectory.position.dt());
  }
  optimize_yaw(request, clock, summary, &result.trajectory);
  finish_plan(pipeline_, clock, result);
  return result;
}

bool ApacePlanner::search_yaw(const PlanRequest& request, const PlanClock& clock, PlanSummary& summary,
                              const Trajectory& traj) {
  const Stopwatch watch;
  StageSummary stage{"yaw_search", true, 0.0, 0, "failed"};
  trace(TraceEvent::kStageBegin, "yaw_search");
  const auto finish = [&](bool ok, std::string end) {
    stage.time_s = watch.elapsed_s();
    stage.ended_by = std::move(end);
    record_stage(summary, stage);
    return ok;
  };
  // The knots' feature sets serve the yaw optimization too, so they are built even when the
  // search itself gets no time.
  knots_.prepare(traj.position);
  double pair_features = 0.0;
  for (int i = 0; i + 1 < knots_.num_knots(); ++i) pair_features += static_cast<double>(knots_.pair_features(i).size());
  summary.mean_pair_features = knots_.num_knots() > 1 ? pair_features / (knots_.num_knots() - 1) : 0.0;
  const double budget_s = clock.stage_budget_s(config_.apace.search_max_time_s, 0.0);
  if (budget_s <= 0.0) {
    summary.warnings.push_back("deadline left no time for the yaw search; using the velocity-direction yaw");
    stage.ran = false;
    return finish(false, "deadline");
  }
  const int knots = knots_.num_knots();
  const double dt = traj.position.dt();
  if (auto s = search_.set_layers(knots, request.start_yaw_rad, world_->limits.yaw_rate_max_radps, dt); !s) {
    summary.warnings.push_back("yaw search: " + s.error().message);
    return finish(false, "failed");
  }
  const YawFactorConstants factor_constants(params_);
  for (int i = 0; i + 1 < knots; ++i) {
    if (watch.elapsed_s() > budget_s) {
      summary.warnings.push_back("yaw search ran out of time; using the velocity-direction yaw");
      return finish(false, "time_budget");
    }
    const auto nf = static_cast<Eigen::Index>(knots_.pair_size(i));
    // Per-candidate visibility of the pair's features from each knot (nf x candidates).
    const auto fill = [&](Eigen::MatrixXd& v, std::span<const double> cands, int k, int side) {
      const auto nc = static_cast<Eigen::Index>(cands.size());
      for (Eigen::Index c = 0; c < nc; ++c) {
        const CameraAxes axes = camera_axes(knots_.thrust(k), cands[static_cast<size_t>(c)]);
        cand_n2_.col(c) = axes.n2;
        cand_n3_.col(c) = axes.n3;
      }
      yaw_candidate_visibility(factor_constants, knots_.pair_bearings(i, side), knots_.pair_v1(i, side),
                               cand_n2_.leftCols(nc), cand_n3_.leftCols(nc), v.topLeftCorner(nf, nc),
                               v_scratch_.topLeftCorner(nf, nc));
      return nc;
    };
    const Eigen::Index rows = fill(v_now_, search_.candidates(i), i, 0);
    v_now_.topLeftCorner(nf, rows).array().colwise() *= knots_.pair_weights(i).array();  // sample weights
    const Eigen::Index cols = fill(v_next_, search_.candidates(i + 1), i + 1, 1);
    search_.gain(i).topLeftCorner(rows, cols).noalias() =
        v_now_.topLeftCorner(nf, rows).transpose() * v_next_.topLeftCorner(nf, cols);
    stage.iterations += static_cast<int>(rows * cols);
  }
  auto solved = search_.solve_dp();
  if (!solved) {
    summary.warnings.push_back("yaw search: " + solved.error().message);
    return finish(false, "failed");
  }
  guide_.assign(solved->yaw_rad.begin(), solved->yaw_rad.end());
  summary.yaw_search_gain = solved->total_gain;
  return finish(true, "done");
}

void ApacePlanner::optimize_yaw(const PlanRequest& request, const PlanClock& clock, PlanSummary& summary,
                                Trajectory* traj) {
  covisibility_.fix_constants(guide_);
  const YawProblem problem{guide_, request.start_yaw_rad, request.start_yaw_rate_radps, traj->position.dt(),
                           world_->limits.yaw_rate_max_radps};
  run_yaw_stage(yaw_, problem, config_.apace.yaw_optimizer.budget, clock, pipeline_, "the yaw primitives", summary,
                traj);
}

}  // namespace apace

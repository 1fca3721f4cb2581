#pragma once
// f_para, the parallax cost (paper, "Position Trajectory Optimization"):
//
//   f_para = sum_i sum_{j in J_i} w_ij h(rho(i, j)),  rho = parallax_angle(P_i, P_i+1, f_j),
//   h(rho) = a2 (rho - rho_thr)^2 when rho > rho_thr, else 0,  rho_thr = nu rho_max dt,
//   w_ij = v1'(theta1(i, j)) = sigmoid(k1' (sin theta1(i, j) - sin alpha1')),
//
// with nu = camera_rate_hz, dt the knot span of the evaluation (rho_thr follows a free span,
// and d f_para / d dt is what rho_thr's shift gives) and theta1(i, j) the vertical
// angle at knot P_i (thrust axis from A_i), as in vertical_covisibility_cost.hpp. The paper
// calls w a constant weight: no gradient flows through it. By default it is evaluated at
// the iterate given to prepare() and frozen for the run (exact gradient of a fixed
// function); PerceptionCostConfig::refresh_parallax_weights re-evaluates it at every call
// instead. J_i holds only the features near enough to the pair to see it under about rho_thr
// (PairFeatureSets::restrict_to_parallax, with a safety factor 2: the far ones add nothing;
// the factor is shared by the knots' motion during a run and a span freed down to half the
// one prepared at, PositionOptimizer's bound),
// so f_para's sets are small. Every feature's term is also multiplied by its sample weight in
// J_i (pair_feature_sets.hpp: J_i is a bounded, stratified subset); the
// inner sums then add up as PerceptionCostConfig::sum says (FeatureSum).
//
// Usage as for VerticalCovisibilityCost: configure() once per map, prepare() before each
// run, evaluate() const, noexcept, allocation-free, ADDING its gradient into grad.
#include <span>

#include "apace/features/feature_cloud.hpp"
#include "apace/perception_cost/pair_feature_sets.hpp"
#include "apace/perception_cost/perception_cost_config.hpp"
#include "apace/position_opt/cost_terms.hpp"
#include "apace/visibility/visibility_model.hpp"

namespace apace {

class ParallaxCost final : public PositionCostTerm {
 public:
  // Allocates every buffer. The cloud must outlive the term. Uses params.k1_para,
  // params.alpha1_para_rad and params.depth_m.
  Status configure(const FeatureCloud* cloud, const VisibilityParams& params, const PerceptionCostConfig& cfg,
                   const LineOfSight* line_of_sight = nullptr);
  // Fixes J_i and the weights w_ij at this iterate. No allocation.
  Status prepare(const Eigen::Matrix3Xd& ctrl, double dt);
  // The same through the PositionCostTerm interface (PositionOptimizer::optimize calls it
  // with the starting point); the outcome is kept in last_prepare_error().
  void prepare(const ControlPointsView& q, double dt) noexcept override;
  ErrorCode last_prepare_error() const noexcept { return prepare_error_; }

  std::string_view name() const noexcept override { return "parallax"; }

  const PairFeatureSets& feature_sets() const noexcept { return sets_; }
  // The frozen weights of pair i, parallel to feature_sets().features(i).
  std::span<const double> weights(int pair) const noexcept;
  // rho_thr at knot span dt.
  double threshold_rad(double dt) const noexcept { return cfg_.camera_rate_hz * cfg_.rho_max_rad * dt; }

 private:
  double do_evaluate(const ControlPointsView& q, double dt, ControlGradView& grad,
                     double* grad_dt) const noexcept override;
  ErrorCode prepare_impl(const Eigen::Ref<const Eigen::Matrix3Xd>& ctrl, double dt) noexcept;

  PairFeatureSets sets_;
  PerceptionCostConfig cfg_;
  ErrorCode prepare_error_ = ErrorCode::kNotConfigured;
  VisibilityParams params_;
  double sin_alpha1_para_ = 0.0;
  std::vector<double> weights_;  // capacity parallel to the sets' id array
};

}  // namespace apace

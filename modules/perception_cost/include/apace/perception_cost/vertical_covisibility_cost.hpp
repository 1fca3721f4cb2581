#pragma once
// f_vc, the vertical covisibility cost (paper, "Position Trajectory Optimization"):
//
//   f_vc = sum_i sum_{j in J_i} (1 + g(theta1(i, j))) (1 + g(theta1(i+1, j))) - 1,
//   g(theta) = a1 (theta - upper)^2 above upper = pi - alpha1 = (pi + vfov) / 2,
//              a1 (theta - lower)^2 below lower = alpha1      = (pi - vfov) / 2, else 0,
//
// where theta1(k, j) is the angle between the thrust axis n1(k) = thrust_axis(A_k) and the
// bearing f_j - P_k, with knot points P_k = (Q_k + 4 Q_k+1 + Q_k+2) / 6 and knot
// accelerations A_k = (Q_k - 2 Q_k+1 + Q_k+2) / dt^2, k = 0 .. N - 3 (so with a free knot
// span, d f_vc / d dt comes through the thrust axes: A_k ~ 1 / dt^2). (The paper's text swaps
// theta_max and theta_min; this is the intended band, see NOTES.md.) Every feature's term is
// multiplied by its sample weight in J_i (pair_feature_sets.hpp: J_i is a bounded,
// stratified subset); the inner sums then add up as
// PerceptionCostConfig::sum says (FeatureSum).
//
// Usage: configure() once per map, prepare() before each optimization run (fixes J_i, see
// pair_feature_sets.hpp), then evaluate() any number of times: const, noexcept, no
// allocation; ADDS its gradient w.r.t. every control point into grad. Before a successful
// prepare() the cost is 0; only pairs both prepared and present in q are evaluated.
//
// Evaluation works per knot, not per pair: knot k sees U_k = J_k-1 u J_k (merged by
// prepare()), so theta1(k, j), g and their gradients are computed once per knot and feature
// and shared by the pairs (k-1, k) and (k, k+1). The per-knot results live in scratch
// buffers sized by configure(): evaluate() is const but NOT safe to call concurrently on one
// object (distinct objects are independent).
#include <cstdint>
#include <vector>

#include "apace/features/feature_cloud.hpp"
#include "apace/perception_cost/pair_feature_sets.hpp"
#include "apace/perception_cost/perception_cost_config.hpp"
#include "apace/position_opt/cost_terms.hpp"
#include "apace/visibility/visibility_model.hpp"

namespace apace {

class VerticalCovisibilityCost final : public PositionCostTerm {
 public:
  // Allocates every buffer. The cloud must outlive the term. Uses params.alpha1_rad and
  // params.depth_m. Errors: those of validate() and PairFeatureSets::configure().
  Status configure(const FeatureCloud* cloud, const VisibilityParams& params, const PerceptionCostConfig& cfg,
                   const LineOfSight* line_of_sight = nullptr);
  // Fixes J_i at this iterate. Errors: see PairFeatureSets::prepare(). No allocation.
  Status prepare(const Eigen::Matrix3Xd& ctrl, double dt);
  // The same through the PositionCostTerm interface (PositionOptimizer::optimize calls it
  // with the starting point); the outcome is kept in last_prepare_error().
  void prepare(const ControlPointsView& q, double dt) noexcept override;
  ErrorCode last_prepare_error() const noexcept { return prepare_error_; }

  std::string_view name() const noexcept override { return "vertical_covisibility"; }

  const PairFeatureSets& feature_sets() const noexcept { return sets_; }
  double lower_rad() const noexcept { return lower_; }
  double upper_rad() const noexcept { return upper_; }

 private:
  double do_evaluate(const ControlPointsView& q, double dt, ControlGradView& grad,
                     double* grad_dt) const noexcept override;
  ErrorCode prepare_impl(const Eigen::Ref<const Eigen::Matrix3Xd>& ctrl, double dt) noexcept;

  void build_knot_sets() noexcept;

  PairFeatureSets sets_;
  PerceptionCostConfig cfg_;
  ErrorCode prepare_error_ = ErrorCode::kNotConfigured;
  double lower_ = 0.0, upper_ = 0.0;
  double sin2_lower_ = 0.0;

  // Fixed by prepare(): the features of U_k, k = 0 .. num_pairs (flat, knot k at
  // knot_begin_[k] .. knot_begin_[k + 1]), as coordinates (SoA), and for every entry m of
  // J_i its position in U_i (in_first_) and in U_i+1 (in_second_), parallel to the sets'
  // id array.
  std::vector<std::int32_t> knot_begin_;
  std::vector<double> ux_, uy_, uz_;
  std::vector<std::int32_t> in_first_, in_second_;

  // Evaluation scratch (see above), parallel to ux_: g(theta1(k, j)), dg/dtheta, the summed
  // dcost/dtheta of the entry; the entries outside the band (local positions) and their
  // d theta1 / d n1 and d theta1 / d b; per knot its outside count and d n1 / d A_k.
  struct Scratch {
    std::vector<double> g, dg, coef;
    std::vector<std::int32_t> out;
    std::vector<Eigen::Vector3d> dn, db;
    std::vector<std::int32_t> num_out;
    std::vector<Eigen::Matrix3d> dn1_da;
  };
  mutable Scratch scratch_;
};

}  // namespace apace

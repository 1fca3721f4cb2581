#pragma once
// Settings of the stage-1 perception terms (paper, "Position Trajectory Optimization").
#include <numbers>

#include "apace/core/error.hpp"
#include "apace/visibility/visibility_model.hpp"

namespace apace {

// How a knot pair's per-feature terms (each times its sample weight) add up.
enum class FeatureSum {
  kTotal,     // the sum, as in the paper: it grows with the feature density
  kPairMean,  // divided by the pair's weight sum: a mean per pair (as the public reference
              // code averages); a pair with one feature weighs as much as one with hundreds
  kPlanMean,  // divided by the plan's mean count of features within depth per pair
              // (PairFeatureSets::mean_support): pairs weigh as in the paper, and the whole
              // does not grow with the feature density
};

struct PerceptionCostConfig {
  double a1 = 10.0;                                   // f_vc potential gain [1/rad^2]
  double a2 = 20.0;                                   // f_para potential gain [1/rad^2]
  double camera_rate_hz = 20.0;                       // nu: image frame rate
  double rho_max_rad = 10.0 * std::numbers::pi / 180.0;  // acceptable parallax per frame
  int max_knots = 160;              // capacity: knot points per spline (N - 2 for N control points)
  int max_features_per_pair = 512;  // K: at most this many features per pair, stratified
  FeatureSum sum = FeatureSum::kTotal;
  // f_para's weight w_ij = v1'(theta1(i, j)) is a constant (no gradient through it). false:
  // it is evaluated once, at the iterate given to prepare(), and frozen for the run, so the
  // cost is a fixed function whose gradient is exact. true: it is re-evaluated at every
  // evaluate() call at the current iterate, still without its gradient (the returned
  // gradient is then not the exact derivative of the returned value).
  bool refresh_parallax_weights = false;
};

// kInvalidArgument unless the gains are finite and >= 0, the rate and rho_max finite and
// > 0, the capacities >= 2 knots and >= 1 feature, and the visibility parameters usable
// (depth_m > 0, alpha1 in (0, pi/2], finite k1_para and alpha1_para).
Status validate(const PerceptionCostConfig& cfg, const VisibilityParams& params);

}  // namespace apace

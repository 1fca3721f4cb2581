#pragma once
// J_i: for each pair of adjacent knot points (P_i, P_i+1) a bounded, weighted subset of the
// features within depth_m of both (closed balls) and, with a line of sight, visible from
// both: at most max_features_per_pair (K) of them, spread over the directions seen from the
// pair's midpoint by StratifiedSubset (features/stratified_subset.hpp), in increasing
// feature index. Each kept feature carries a sample weight; the weighted sum of a
// per-feature quantity over J_i estimates its sum over all the pair's visible features, and
// divided by weight_sum(i) its mean. Below K candidates every weight is 1 (without a line of
// sight: J_i is then exactly the full set).
//
// The sets are computed by prepare() from the initial iterate and then held FIXED for a
// whole optimization run. A set recomputed during the run would make the cost
// discontinuous (features appearing or vanishing between two evaluations break the line
// search), and it would let the optimizer lower the cost by pushing features out of depth
// instead of keeping them covisible.
//
// Capacity is fixed by configure(): up to max_knots knot points (max_knots - 1 pairs) and K
// features per pair. prepare() never allocates: it queries the cloud for a ball of radius
// depth_m around the pair's midpoint (which contains both depth balls' intersection) into
// a scratch buffer as large as the cloud, filters by both distances, then subsamples.
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "apace/core/error.hpp"
#include "apace/features/feature_cloud.hpp"
#include "apace/features/stratified_subset.hpp"
#include "apace/map/line_of_sight.hpp"
#include "apace/perception_cost/perception_cost_config.hpp"

namespace apace {

class PairFeatureSets {
 public:
  // The cloud (and the line of sight, when given) must outlive this object (and any later
  // rebuild of the cloud needs a new configure). Errors: kInvalidArgument (null cloud,
  // depth_m <= 0, max_knots < 2, max_features_per_pair < 1).
  Status configure(const FeatureCloud* cloud, double depth_m, int max_knots, int max_features_per_pair,
                   const LineOfSight* line_of_sight = nullptr);
  bool configured() const noexcept { return cloud_ != nullptr; }
  // Keeps only features that can see the pair's segment P_i P_i+1 under an angle near the
  // parallax threshold rho_thr = rate x dt: a feature farther than L / (2 tan(rho_thr / 2))
  // from the segment's midpoint (L = |P_i+1 - P_i|) sees it under less than rho_thr, so it
  // cannot add to f_para. The radius is multiplied by `safety` (>= 1), because the sets are
  // held fixed while the optimizer moves the knots. rate <= 0 turns the filter off.
  void restrict_to_parallax(double threshold_rate_radps, double safety) noexcept {
    parallax_rate_ = threshold_rate_radps;
    parallax_safety_ = safety;
  }

  // Computes J_i for the knot pairs of ctrl (3 x N, N >= 4: N - 3 pairs) at knot span dt.
  // Errors: kNotConfigured, kInvalidArgument (N < 4, dt not finite and > 0, non-finite
  // control points), kCapacityExceeded (N - 2 > max_knots). On error the sets are empty
  // (the terms then cost 0). try_prepare() returns the code only and never allocates;
  // prepare() adds a message (allocating only on error).
  ErrorCode try_prepare(const Eigen::Ref<const Eigen::Matrix3Xd>& ctrl, double dt) noexcept;
  Status prepare(const Eigen::Ref<const Eigen::Matrix3Xd>& ctrl, double dt);
  // The Status (with message) for a try_prepare() code on num_ctrl control points.
  Status describe(ErrorCode code, Eigen::Index num_ctrl) const;

  int num_pairs() const noexcept { return num_pairs_; }
  // Feature indices (into cloud()->points()) of pair i, 0 <= i < num_pairs().
  std::span<const std::int32_t> features(int pair) const noexcept;
  // Their sample weights (parallel to features(i)) and the weights' sum: the estimated count
  // of the pair's visible features.
  std::span<const double> weights(int pair) const noexcept;
  double weight_sum(int pair) const noexcept;
  double mean_weight_sum() const noexcept { return mean_weight_sum_; }  // over the prepared pairs
  // The mean over the prepared pairs of the features within depth of both knots (before the
  // line of sight, the parallax restriction and the subsampling): what FeatureSum::kPlanMean
  // divides by, the same for every term over the same cloud.
  double mean_support() const noexcept { return mean_support_; }
  // The factor on pair i's weighted sum for the given way of adding up (0 for an empty pair).
  double pair_scale(int pair, FeatureSum sum) const noexcept;
  std::size_t slot(int pair) const noexcept {  // offset of pair's first entry in a capacity array
    return static_cast<std::size_t>(pair) * static_cast<std::size_t>(max_per_pair_);
  }
  std::size_t capacity() const noexcept { return ids_.size(); }
  const FeatureCloud* cloud() const noexcept { return cloud_; }
  double depth_m() const noexcept { return depth_m_; }
  int max_knots() const noexcept { return max_knots_; }

  // Of the last prepare(): pairs that held more than K candidates (within depth of both), and
  // how many candidates were left out of them in total (subsampled away or occluded).
  int truncated_pairs() const noexcept { return truncated_pairs_; }
  std::size_t dropped_features() const noexcept { return dropped_features_; }
  std::size_t total_features() const noexcept;  // sum of |J_i|

 private:
  double near_radius(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double dt) const noexcept;

  const FeatureCloud* cloud_ = nullptr;
  double depth_m_ = 0.0;
  int max_knots_ = 0;
  int max_per_pair_ = 0;
  const LineOfSight* line_of_sight_ = nullptr;
  double parallax_rate_ = 0.0;
  double parallax_safety_ = 1.0;
  StratifiedSubset subset_;
  std::vector<std::int32_t> scratch_;     // cloud size: one unfiltered ball query
  std::vector<std::int32_t> candidates_;  // cloud size: within depth of both knots
  std::vector<std::int32_t> ids_;         // (max_knots - 1) x max_per_pair
  std::vector<double> weights_;           // parallel to ids_
  std::vector<std::int32_t> count_;       // max_knots - 1
  std::vector<double> weight_sum_;        // max_knots - 1
  double mean_weight_sum_ = 0.0;          // over the prepared pairs
  double mean_support_ = 0.0;
  int num_pairs_ = 0;
  int truncated_pairs_ = 0;
  std::size_t dropped_features_ = 0;
};

}  // namespace apace

#pragma once
// The perception view of a position trajectory at its knots, shared by APACE's yaw search
// and yaw optimization: knot positions, thrust axes, and for each pair of consecutive knots
// the features within the camera depth of both that are vertically visible from both
// (v1 v1' above a threshold; the rest cannot contribute to covisibility at any yaw) and,
// with a line of sight, not occluded from either: at most max_features_per_pair of them,
// stratified over directions with sample weights (features/stratified_subset.hpp), as the
// stage-1 terms' pair sets are. Covisibility sums over a pair weigh each feature by its
// sample weight, so they estimate the sums over all the pair's visible features.
// Bearings are stored column-wise (3 x n per pair and side) so that the yaw-dependent
// factors of all of a pair's features come from one matrix product and vectorized sigmoids.
// configure() sizes everything; prepare() and the kernels below allocate nothing.
#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "apace/bspline/uniform_bspline.hpp"
#include "apace/core/error.hpp"
#include "apace/features/feature_cloud.hpp"
#include "apace/features/stratified_subset.hpp"
#include "apace/map/line_of_sight.hpp"
#include "apace/visibility/camera_axes.hpp"
#include "apace/visibility/visibility_model.hpp"

namespace apace {

// The yaw-dependent factors of the visibility model: v2 (front/back) and v3 (horizontal),
// the same sigmoids as visibility_model.hpp, specialised for the yaw stage where only n2 and
// n3 move.
struct YawFactorConstants {
  double k2, cos_alpha2, k3, sin_alpha3;
  explicit YawFactorConstants(const VisibilityParams& p);
};

using BearingsView = Eigen::Ref<const Eigen::Matrix3Xd>;
using ValuesView = Eigen::Ref<const Eigen::VectorXd>;

// Visibility v1 v2 v3 of every bearing for each camera in `n2`/`n3` (3 x C, one column per
// candidate yaw): out(q, c) = v1(q) v2(q, c) v3(q, c). `out` and `scratch` are n x C.
void yaw_candidate_visibility(const YawFactorConstants& k, const BearingsView& bearings, const ValuesView& v1,
                              const Eigen::Ref<const Eigen::Matrix3Xd>& n2, const Eigen::Ref<const Eigen::Matrix3Xd>& n3,
                              Eigen::Ref<Eigen::MatrixXd> out, Eigen::Ref<Eigen::MatrixXd> scratch) noexcept;

// v2 of every bearing for one camera: out(q).
void front_factor(const YawFactorConstants& k, const BearingsView& bearings, const Eigen::Vector3d& n2,
                  Eigen::Ref<Eigen::VectorXd> out) noexcept;

// v3 of every bearing for one camera and its derivative w.r.t. yaw, given d n3 / d yaw.
// `scratch` is n x 2.
void horizontal_factor(const YawFactorConstants& k, const BearingsView& bearings, const Eigen::Vector3d& n3,
                       const Eigen::Vector3d& dn3_dyaw, Eigen::Ref<Eigen::VectorXd> v3, Eigen::Ref<Eigen::VectorXd> dv3,
                       Eigen::Ref<Eigen::MatrixX2d> scratch) noexcept;

class KnotPerception {
 public:
  // The cloud and the line of sight (optional) must outlive this object.
  Status configure(const FeatureCloud* cloud, const VisibilityParams& params, int max_knots, int max_features_per_pair,
                   const LineOfSight* line_of_sight = nullptr);
  void prepare(const PositionSpline& position) noexcept;

  int num_knots() const noexcept { return num_knots_; }
  int num_knots_capacity() const noexcept { return max_knots_; }
  const Eigen::Vector3d& knot_position(int k) const noexcept { return p_[k]; }
  const Eigen::Vector3d& thrust(int k) const noexcept { return n1_[k]; }
  // Features of the pair (k, k+1), k = 0 .. num_knots - 2.
  std::span<const std::int32_t> pair_features(int k) const noexcept {
    return {pairs_.data() + slot(k), static_cast<size_t>(pair_count_[k])};
  }
  int pair_size(int k) const noexcept { return pair_count_[k]; }
  const Eigen::Vector3d& feature(std::int32_t j) const noexcept { return cloud_->points()[static_cast<size_t>(j)]; }
  // Unit bearings (3 x pair_size) of the pair's features from knot k (side 0) or k + 1
  // (side 1), and their yaw-independent vertical visibility v1 there.
  auto pair_bearings(int k, int side) const noexcept {
    return bearings_[side].middleCols(static_cast<Eigen::Index>(slot(k)), pair_count_[k]);
  }
  auto pair_v1(int k, int side) const noexcept {
    return v1_[side].segment(static_cast<Eigen::Index>(slot(k)), pair_count_[k]);
  }
  // Weights of the pair's features (pair_size values): each one's sample weight divided by
  // mean_pair_weight(), so that sums over all pairs estimate the plan's mean per pair and do
  // not grow with the feature density.
  auto pair_weights(int k) const noexcept {
    return weights_.segment(static_cast<Eigen::Index>(slot(k)), pair_count_[k]);
  }
  const VisibilityParams& params() const noexcept { return params_; }
  // The mean over the pairs of their sample-weight sums: the estimated number of visible
  // features per knot pair.
  double mean_pair_weight() const noexcept { return mean_pair_weight_; }
  int truncated_pairs() const noexcept { return truncated_; }  // pairs with more than K candidates
  int max_features_per_pair() const noexcept { return max_per_pair_; }

 private:
  void normalize_weights() noexcept;
  size_t slot(int k) const noexcept { return static_cast<size_t>(k) * static_cast<size_t>(max_per_pair_); }

  const FeatureCloud* cloud_ = nullptr;
  VisibilityParams params_{};
  int max_knots_ = 0;
  int max_per_pair_ = 0;
  int num_knots_ = 0;
  int truncated_ = 0;
  double mean_pair_weight_ = 0.0;
  std::vector<Eigen::Vector3d> p_, n1_;
  std::vector<std::int32_t> pairs_;      // max_knots x max_per_pair
  Eigen::Matrix3Xd bearings_[2];         // 3 x (max_knots x max_per_pair), per side
  Eigen::VectorXd v1_[2];                // max_knots x max_per_pair, per side
  Eigen::VectorXd weights_;              // max_knots x max_per_pair
  std::vector<int> pair_count_;
  std::vector<std::int32_t> query_;      // scratch for sphere queries
  std::vector<std::int32_t> candidates_;  // scratch: the query's features that pass the filters
  std::vector<double> sample_weights_;    // scratch: max_per_pair
  const LineOfSight* line_of_sight_ = nullptr;
  StratifiedSubset subset_;
};

}  // namespace apace

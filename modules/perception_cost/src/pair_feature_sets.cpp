#include "apace/perception_cost/pair_feature_sets.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "apace/bspline/uniform_bspline.hpp"

namespace apace {

namespace {

// The subset predicate of a knot pair: a feature both knots have a clear line of sight to.
class VisibleFromBothKnots final : public StratifiedSubset::Predicate {
 public:
  VisibleFromBothKnots(const LineOfSight* line_of_sight, std::span<const Eigen::Vector3d> points,
                       const Eigen::Vector3d& p0, const Eigen::Vector3d& p1) noexcept
      : line_of_sight_(line_of_sight), points_(points), p0_(p0), p1_(p1) {}
  bool keep(std::int32_t id) const noexcept override {
    const Eigen::Vector3d& f = points_[static_cast<std::size_t>(id)];
    return line_of_sight_->clear(p0_, f) && line_of_sight_->clear(p1_, f);
  }

 private:
  const LineOfSight* line_of_sight_;
  std::span<const Eigen::Vector3d> points_;
  Eigen::Vector3d p0_, p1_;
};

}  // namespace

Status PairFeatureSets::configure(const FeatureCloud* cloud, double depth_m, int max_knots,
                                  int max_features_per_pair, const LineOfSight* line_of_sight) {
  cloud_ = nullptr;
  num_pairs_ = 0;
  if (cloud == nullptr) return make_error(ErrorCode::kInvalidArgument, "perception: null feature cloud");
  if (!std::isfinite(depth_m) || !(depth_m > 0.0)) {
    return make_error(ErrorCode::kInvalidArgument, "perception: depth_m must be finite and > 0");
  }
  if (max_knots < 2 || max_features_per_pair < 1) {
    return make_error(ErrorCode::kInvalidArgument,
                      "perception: max_knots must be >= 2 and max_features_per_pair >= 1");
  }
  depth_m_ = depth_m;
  max_knots_ = max_knots;
  max_per_pair_ = max_features_per_pair;
  const auto pairs = static_cast<std::size_t>(max_knots - 1);
  line_of_sight_ = line_of_sight;
  scratch_.assign(cloud->size(), 0);
  candidates_.assign(cloud->size(), 0);
  if (auto s = subset_.configure(cloud->size()); !s) return s;
  ids_.assign(pairs * static_cast<std::size_t>(max_features_per_pair), 0);
  weights_.assign(ids_.size(), 0.0);
  count_.assign(pairs, 0);
  weight_sum_.assign(pairs, 0.0);
  cloud_ = cloud;
  return {};
}

double PairFeatureSets::near_radius(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double dt) const noexcept {
  const double threshold = parallax_rate_ * dt;
  if (!(threshold > 0.0) || !(threshold < std::numbers::pi)) return depth_m_;
  const double radius = parallax_safety_ * (p1 - p0).norm() / (2.0 * std::tan(0.5 * threshold));
  return std::min(depth_m_, radius);
}

ErrorCode PairFeatureSets::try_prepare(const Eigen::Ref<const Eigen::Matrix3Xd>& ctrl, double dt) noexcept {
  num_pairs_ = 0;
  truncated_pairs_ = 0;
  dropped_features_ = 0;
  mean_weight_sum_ = 0.0;
  mean_support_ = 0.0;
  if (!configured()) return ErrorCode::kNotConfigured;
  const int n = static_cast<int>(ctrl.cols());
  if (n < kSplineDegree + 1 || !std::isfinite(dt) || !(dt > 0.0) || !ctrl.allFinite()) {
    return ErrorCode::kInvalidArgument;
  }
  if (n - 2 > max_knots_) return ErrorCode::kCapacityExceeded;

  const std::span<const Eigen::Vector3d> pts = cloud_->points();
  const double depth2 = depth_m_ * depth_m_;
  const Eigen::Vector3d w = knot_weights(0, dt);
  const int pairs = n - 3;
  double support_total = 0.0;
  Eigen::Vector3d p0 = ctrl.middleCols<3>(0) * w;
  for (int i = 0; i < pairs; ++i) {
    const Eigen::Vector3d p1 = ctrl.middleCols<3>(i + 1) * w;
    // |f - m|^2 = (|f - p0|^2 + |f - p1|^2) / 2 - |p1 - p0|^2 / 4 <= depth^2 for every f
    // within depth of both, so the ball around the midpoint m loses none of them.
    const Eigen::Vector3d mid = 0.5 * (p0 + p1);
    const std::size_t found = cloud_->query_sphere(mid, depth_m_, scratch_);
    const double near = near_radius(p0, p1, dt);
    const double near2 = near * near;
    std::size_t nc = 0, support = 0;
    for (std::size_t k = 0; k < found; ++k) {
      const std::int32_t j = scratch_[k];
      const Eigen::Vector3d& f = pts[static_cast<std::size_t>(j)];
      if ((f - p0).squaredNorm() > depth2 || (f - p1).squaredNorm() > depth2) continue;
      ++support;
      if ((f - mid).squaredNorm() <= near2) candidates_[nc++] = j;
    }
    support_total += static_cast<double>(support);
    const auto cap = static_cast<std::size_t>(max_per_pair_);
    const VisibleFromBothKnots visible(line_of_sight_, pts, p0, p1);
    const std::size_t kept =
        subset_.select(pts, std::span<const std::int32_t>(candidates_.data(), nc), mid,
                       std::span<std::int32_t>(ids_.data() + slot(i), cap),
                       std::span<double>(weights_.data() + slot(i), cap), line_of_sight_ ? &visible : nullptr);
    double sum = 0.0;
    for (std::size_t k = 0; k < kept; ++k) sum += weights_[slot(i) + k];
    count_[static_cast<std::size_t>(i)] = static_cast<std::int32_t>(kept);
    weight_sum_[static_cast<std::size_t>(i)] = sum;
    truncated_pairs_ += nc > cap ? 1 : 0;
    dropped_features_ += nc - kept;
    p0 = p1;
  }
  num_pairs_ = pairs;
  double total = 0.0;
  for (int i = 0; i < pairs; ++i) total += weight_sum_[static_cast<std::size_t>(i)];
  mean_weight_sum_ = pairs > 0 ? total / pairs : 0.0;
  mean_support_ = pairs > 0 ? support_total / pairs : 0.0;
  return ErrorCode::kOk;
}

Status PairFeatureSets::prepare(const Eigen::Ref<const Eigen::Matrix3Xd>& ctrl, double dt) {
  return describe(try_prepare(ctrl, dt), ctrl.cols());
}

Status PairFeatureSets::describe(ErrorCode code, Eigen::Index num_ctrl) const {
  switch (code) {
    case ErrorCode::kOk:
      return {};
    case ErrorCode::kNotConfigured:
      return make_error(ErrorCode::kNotConfigured, "perception: prepare() before configure()");
    case ErrorCode::kCapacityExceeded:
      return make_error(ErrorCode::kCapacityExceeded, "perception: " + std::to_string(num_ctrl - 2) +
                                                          " knot points exceed max_knots " + std::to_string(max_knots_));
    default:
      return make_error(ErrorCode::kInvalidArgument,
                        "perception: need >= 4 finite control points and a finite knot span > 0");
  }
}

std::span<const std::int32_t> PairFeatureSets::features(int pair) const noexcept {
  if (pair < 0 || pair >= num_pairs_) return {};
  return {ids_.data() + slot(pair), static_cast<std::size_t>(count_[static_cast<std::size_t>(pair)])};
}

std::span<const double> PairFeatureSets::weights(int pair) const noexcept {
  if (pair < 0 || pair >= num_pairs_) return {};
  return {weights_.data() + slot(pair), static_cast<std::size_t>(count_[static_cast<std::size_t>(pair)])};
}

double PairFeatureSets::weight_sum(int pair) const noexcept {
  if (pair < 0 || pair >= num_pairs_) return 0.0;
  return weight_sum_[static_cast<std::size_t>(pair)];
}

double PairFeatureSets::pair_scale(int pair, FeatureSum sum) const noexcept {
  const double w = weight_sum(pair);
  if (!(w > 0.0)) return 0.0;
  switch (sum) {
    case FeatureSum::kPairMean: return 1.0 / w;
    case FeatureSum::kPlanMean: return 1.0 / mean_support_;
    case FeatureSum::kTotal: break;
  }
  return 1.0;
}

std::size_t PairFeatureSets::total_features() const noexcept {
  std::size_t total = 0;
  for (int i = 0; i < num_pairs_; ++i) total += static_cast<std::size_t>(count_[static_cast<std::size_t>(i)]);
  return total;
}

}  // namespace apace

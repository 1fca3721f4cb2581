#include "apace/planner/knot_perception.hpp"

#include <algorithm>
#include <cmath>


namespace apace {

namespace {
// Below this, v1(i) v1(i+1) makes a feature's covisibility negligible at every yaw.
constexpr double kMinVerticalVisibility = 1e-4;
// s3 = |n3 x u| below this: u is along n3, where v3 has a kink; its derivative is taken as 0.
constexpr double kMinSine = 1e-9;

// Logistic sigmoid, coefficient-wise; Eigen vectorizes exp(), which is what makes the
// per-feature loops cheap.
template <typename Array>
auto sigmoid(const Array& x) {
  return 1.0 / (1.0 + (-x).exp());
}
}  // namespace

YawFactorConstants::YawFactorConstants(const VisibilityParams& p)
    : k2(p.k2), cos_alpha2(std::cos(p.alpha2_rad)), k3(p.k3), sin_alpha3(std::sin(p.alpha3_rad)) {}

void yaw_candidate_visibility(const YawFactorConstants& k, const BearingsView& bearings, const ValuesView& v1,
                              const Eigen::Ref<const Eigen::Matrix3Xd>& n2, const Eigen::Ref<const Eigen::Matrix3Xd>& n3,
                              Eigen::Ref<Eigen::MatrixXd> out, Eigen::Ref<Eigen::MatrixXd> scratch) noexcept {
  out.noalias() = bearings.transpose() * n2;      // cos of the angle to the optical axis
  scratch.noalias() = bearings.transpose() * n3;  // cos of the angle to the left axis
  auto a2 = out.array();
  auto a3 = scratch.array();
  a3 = sigmoid(k.k3 * ((1.0 - a3.square()).max(0.0).sqrt() - k.sin_alpha3));
  a2 = sigmoid(k.k2 * (a2 - k.cos_alpha2)) * a3;
  a2.colwise() *= v1.array();
}

void front_factor(const YawFactorConstants& k, const BearingsView& bearings, const Eigen::Vector3d& n2,
                  Eigen::Ref<Eigen::VectorXd> out) noexcept {
  out.noalias() = bearings.transpose() * n2;
  out.array() = sigmoid(k.k2 * (out.array() - k.cos_alpha2));
}

void horizontal_factor(const YawFactorConstants& k, const BearingsView& bearings, const Eigen::Vector3d& n3,
                       const Eigen::Vector3d& dn3_dyaw, Eigen::Ref<Eigen::VectorXd> v3, Eigen::Ref<Eigen::VectorXd> dv3,
                       Eigen::Ref<Eigen::MatrixX2d> scratch) noexcept {
  scratch.col(0).noalias() = bearings.transpose() * n3;        // c3 = n3 . u
  scratch.col(1).noalias() = bearings.transpose() * dn3_dyaw;  // d c3 / d yaw
  const auto c3 = scratch.col(0).array();
  const auto dc3 = scratch.col(1).array();
  // s3 = |n3 x u| for unit vectors; d s3 / d yaw = -c3 dc3 / s3.
  dv3.array() = (1.0 - c3.square()).max(0.0).sqrt();
  v3.array() = sigmoid(k.k3 * (dv3.array() - k.sin_alpha3));
  dv3.array() = (dv3.array() > kMinSine).select(-c3 * dc3 / dv3.array().max(kMinSine), 0.0) * k.k3 *
                v3.array() * (1.0 - v3.array());
}

Status KnotPerception::configure(const FeatureCloud* cloud, const VisibilityParams& params, int max_knots,
                                 int max_features_per_pair, const LineOfSight* line_of_sight) {
  if (cloud == nullptr || max_knots < 2 || max_features_per_pair < 1) {
    return make_error(ErrorCode::kInvalidArgument, "knot perception: bad configuration");
  }
  cloud_ = cloud;
  params_ = params;
  max_knots_ = max_knots;
  max_per_pair_ = max_features_per_pair;
  line_of_sight_ = line_of_sight;
  const auto slots = static_cast<Eigen::Index>(max_knots) * max_features_per_pair;
  p_.assign(static_cast<size_t>(max_knots), Eigen::Vector3d::Zero());
  n1_.assign(static_cast<size_t>(max_knots), Eigen::Vector3d::UnitZ());
  pairs_.assign(static_cast<size_t>(slots), 0);
  for (int side = 0; side < 2; ++side) {
    bearings_[side].setZero(3, slots);
    v1_[side].setZero(slots);
  }
  weights_.setZero(slots);
  pair_count_.assign(static_cast<size_t>(max_knots), 0);
  const std::size_t cloud_slots = std::max<std::size_t>(cloud->size(), 1);
  query_.assign(cloud_slots, 0);
  candidates_.assign(cloud_slots, 0);
  sample_weights_.assign(static_cast<size_t>(max_features_per_pair), 0.0);
  return subset_.configure(cloud_slots);
}

namespace {

// A pair's feature counts when both knots see it vertically (v1 v1' above the threshold) and,
// with a line of sight, unoccluded.
class VisibleAtKnots final : public StratifiedSubset::Predicate {
 public:
  VisibleAtKnots(const VisibilityParams& params, const LineOfSight* los, std::span<const Eigen::Vector3d> pts,
                 const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const CameraAxes& a0, const CameraAxes& a1)
      : params_(params), los_(los), pts_(pts), p0_(p0), p1_(p1), a0_(a0), a1_(a1) {}
  bool keep(std::int32_t id) const noexcept override {
    const Eigen::Vector3d& f = pts_[static_cast<std::size_t>(id)];
    const double v = visibility_factors(params_, a0_, p0_, f).v1 * visibility_factors(params_, a1_, p1_, f).v1;
    if (v < kMinVerticalVisibility) return false;
    return los_ == nullptr || (los_->clear(p0_, f) && los_->clear(p1_, f));
  }

 private:
  const VisibilityParams& params_;
  const LineOfSight* los_;
  std::span<const Eigen::Vector3d> pts_;
  const Eigen::Vector3d& p0_;
  const Eigen::Vector3d& p1_;
  const CameraAxes& a0_;
  const CameraAxes& a1_;
};

}  // namespace

void KnotPerception::prepare(const PositionSpline& position) noexcept {
  num_knots_ = std::min(position.num_knot_points(), max_knots_);
  truncated_ = 0;
  mean_pair_weight_ = 0.0;
  for (int k = 0; k < num_knots_; ++k) {
    p_[k] = position.knot(k, 0);
    n1_[k] = thrust_axis(position.knot(k, 2));
  }
  const std::span<const Eigen::Vector3d> pts = cloud_->points();
  const double depth = params_.depth_m;
  const double depth2 = depth * depth;
  for (int k = 0; k + 1 < num_knots_; ++k) {
    const Eigen::Vector3d mid = 0.5 * (p_[k] + p_[k + 1]);
    const std::size_t found = cloud_->query_sphere(mid, depth, query_);
    const CameraAxes a0 = camera_axes(n1_[k], 0.0), a1 = camera_axes(n1_[k + 1], 0.0);  // v1 ignores yaw
    std::size_t nc = 0;
    for (std::size_t q = 0; q < found; ++q) {
      const Eigen::Vector3d& f = pts[static_cast<size_t>(query_[q])];
      if ((f - p_[k]).squaredNorm() > depth2 || (f - p_[k + 1]).squaredNorm() > depth2) continue;
      candidates_[nc++] = query_[q];
    }
    truncated_ += nc > static_cast<std::size_t>(max_per_pair_) ? 1 : 0;
    // The vertical-visibility filter and the line of sight are the subset's predicate, so
    // only the candidates it tests pay for them (about K / kept fraction, not all).
    const VisibleAtKnots visible(params_, line_of_sight_, pts, p_[k], p_[k + 1], a0, a1);
    const std::size_t kept = subset_.select(
        pts, std::span<const std::int32_t>(candidates_.data(), nc), mid,
        std::span<std::int32_t>(pairs_.data() + slot(k), static_cast<size_t>(max_per_pair_)), sample_weights_,
        &visible);
    pair_count_[k] = static_cast<int>(kept);
    for (std::size_t m = 0; m < kept; ++m) {
      const auto s = static_cast<Eigen::Index>(slot(k) + m);
      const Eigen::Vector3d& f = pts[static_cast<size_t>(pairs_[static_cast<size_t>(s)])];
      const Eigen::Vector3d b0 = f - p_[k], b1 = f - p_[k + 1];
      const double n0 = b0.norm(), n1 = b1.norm();
      bearings_[0].col(s) = n0 > 1e-9 ? Eigen::Vector3d(b0 / n0) : Eigen::Vector3d::UnitX();
      bearings_[1].col(s) = n1 > 1e-9 ? Eigen::Vector3d(b1 / n1) : Eigen::Vector3d::UnitX();
      v1_[0][s] = visibility_factors(params_, a0, p_[k], f).v1;
      v1_[1][s] = visibility_factors(params_, a1, p_[k + 1], f).v1;
      weights_[s] = sample_weights_[m];
    }
  }
  normalize_weights();
}

// Divides every sample weight by the mean weight sum per pair, so covisibility sums over
// the pairs do not grow with the feature density.
void KnotPerception::normalize_weights() noexcept {
  const int pairs = std::max(num_knots_ - 1, 0);
  double total = 0.0;
  for (int k = 0; k < pairs; ++k) total += pair_weights(k).sum();
  mean_pair_weight_ = pairs > 0 ? total / pairs : 0.0;
  if (!(mean_pair_weight_ > 0.0)) return;
  for (int k = 0; k < pairs; ++k) {
    weights_.segment(static_cast<Eigen::Index>(slot(k)), pair_count_[k]) /= mean_pair_weight_;
  }
}

}  // namespace apace

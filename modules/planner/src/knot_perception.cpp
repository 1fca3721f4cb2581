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
                                 int max_features_per_pair) {
  if (cloud == nullptr || max_knots < 2 || max_features_per_pair < 1) {
    return make_error(ErrorCode::kInvalidArgument, "knot perception: bad configuration");
  }
  cloud_ = cloud;
  params_ = params;
  max_knots_ = max_knots;
  max_per_pair_ = max_features_per_pair;
  const auto slots = static_cast<Eigen::Index>(max_knots) * max_features_per_pair;
  p_.assign(static_cast<size_t>(max_knots), Eigen::Vector3d::Zero());
  n1_.assign(static_cast<size_t>(max_knots), Eigen::Vector3d::UnitZ());
  pairs_.assign(static_cast<size_t>(slots), 0);
  for (int side = 0; side < 2; ++side) {
    bearings_[side].setZero(3, slots);
    v1_[side].setZero(slots);
  }
  pair_count_.assign(static_cast<size_t>(max_knots), 0);
  query_.assign(static_cast<size_t>(std::max<std::size_t>(cloud->size(), 1)), 0);
  return {};
}

void KnotPerception::prepare(const PositionSpline& position) noexcept {
  num_knots_ = std::min(position.num_knot_points(), max_knots_);
  truncated_ = 0;
  for (int k = 0; k < num_knots_; ++k) {
    p_[k] = position.knot(k, 0);
    n1_[k] = thrust_axis(position.knot(k, 2));
  }
  const double depth = params_.depth_m;
  const double depth2 = depth * depth;
  for (int k = 0; k + 1 < num_knots_; ++k) {
    int& count = pair_count_[k];
    count = 0;
    const Eigen::Vector3d mid = 0.5 * (p_[k] + p_[k + 1]);
    const std::size_t found = cloud_->query_sphere(mid, depth, query_);
    const CameraAxes a0 = camera_axes(n1_[k], 0.0), a1 = camera_axes(n1_[k + 1], 0.0);  // v1 ignores yaw
    for (std::size_t q = 0; q < found; ++q) {
      const Eigen::Vector3d& f = cloud_->points()[static_cast<size_t>(query_[q])];
      const Eigen::Vector3d b0 = f - p_[k], b1 = f - p_[k + 1];
      if (b0.squaredNorm() > depth2 || b1.squaredNorm() > depth2) continue;
      const double v1_0 = visibility_factors(params_, a0, p_[k], f).v1;
      const double v1_1 = visibility_factors(params_, a1, p_[k + 1], f).v1;
      if (v1_0 * v1_1 < kMinVerticalVisibility) continue;
      if (count == max_per_pair_) {
        ++truncated_;
        break;
      }
      const auto s = static_cast<Eigen::Index>(slot(k)) + count;
      const double n0 = b0.norm(), n1 = b1.norm();
      bearings_[0].col(s) = n0 > 1e-9 ? Eigen::Vector3d(b0 / n0) : Eigen::Vector3d::UnitX();
      bearings_[1].col(s) = n1 > 1e-9 ? Eigen::Vector3d(b1 / n1) : Eigen::Vector3d::UnitX();
      v1_[0][s] = v1_0;
      v1_[1][s] = v1_1;
      pairs_[static_cast<size_t>(s)] = query_[q];
      ++count;
    }
  }
}

}  // namespace apace

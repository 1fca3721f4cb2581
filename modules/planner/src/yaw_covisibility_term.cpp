#include "apace/planner/yaw_covisibility_term.hpp"

#include <algorithm>

#include "apace/bspline/uniform_bspline.hpp"
#include "apace/visibility/camera_axes.hpp"

namespace apace {

Status YawCovisibilityTerm::configure(const KnotPerception* knots) {
  if (knots == nullptr) return make_error(ErrorCode::kInvalidArgument, "covisibility term needs knots");
  knots_ = knots;
  max_per_pair_ = knots->max_features_per_pair();
  const auto slots = static_cast<Eigen::Index>(max_per_pair_) * knots->num_knots_capacity();
  for (int side = 0; side < 2; ++side) {
    bearings_[side].setZero(3, slots);
    v3_[side].setZero(max_per_pair_);
    dv3_[side].setZero(max_per_pair_);
  }
  c_.setZero(slots);
  dots_.setZero(max_per_pair_, 2);
  count_.assign(static_cast<size_t>(knots->num_knots_capacity()), 0);
  pairs_ = 0;
  return {};
}

void YawCovisibilityTerm::fix_constants(std::span<const double> yaw) noexcept {
  const KnotPerception& kp = *knots_;
  const YawFactorConstants k(kp.params());
  pairs_ = std::max(0, std::min(kp.num_knots(), static_cast<int>(yaw.size())) - 1);
  for (int i = 0; i < pairs_; ++i) {
    const int n = kp.pair_size(i);
    const CameraAxes a0 = camera_axes(kp.thrust(i), yaw[i]);
    const CameraAxes a1 = camera_axes(kp.thrust(i + 1), yaw[i + 1]);
    auto v2_0 = v3_[0].head(n);
    auto v2_1 = v3_[1].head(n);
    front_factor(k, kp.pair_bearings(i, 0), a0.n2, v2_0);
    front_factor(k, kp.pair_bearings(i, 1), a1.n2, v2_1);
    const auto v1_0 = kp.pair_v1(i, 0);
    const auto v1_1 = kp.pair_v1(i, 1);
    const auto b0 = kp.pair_bearings(i, 0);
    const auto b1 = kp.pair_bearings(i, 1);
    const auto sample = kp.pair_weights(i);
    const Eigen::Index base = static_cast<Eigen::Index>(i) * max_per_pair_;
    int kept = 0;
    for (int q = 0; q < n; ++q) {
      const double c = v1_0[q] * v2_0[q] * v1_1[q] * v2_1[q];
      if (c < kMinWeight) continue;
      bearings_[0].col(base + kept) = b0.col(q);
      bearings_[1].col(base + kept) = b1.col(q);
      c_[base + kept] = sample[q] * c;
      ++kept;
    }
    count_[static_cast<size_t>(i)] = kept;
  }
}

int YawCovisibilityTerm::active_features() const noexcept {
  int total = 0;
  for (int i = 0; i < pairs_; ++i) total += count_[static_cast<size_t>(i)];
  return total;
}

double YawCovisibilityTerm::evaluate(std::span<const double> xi, double dt, std::span<double> grad) const noexcept {
  const KnotPerception& kp = *knots_;
  const YawFactorConstants k(kp.params());
  const Eigen::Vector3d w = knot_weights(0, dt);
  const int pairs = std::min(pairs_, static_cast<int>(xi.size()) - 3);
  CameraAxesJacobians j0, j1;
  double total = 0.0;
  for (int i = 0; i < pairs; ++i) {
    const int n = count_[static_cast<size_t>(i)];
    if (n == 0) continue;
    const double psi0 = w[0] * xi[i] + w[1] * xi[i + 1] + w[2] * xi[i + 2];
    const double psi1 = w[0] * xi[i + 1] + w[1] * xi[i + 2] + w[2] * xi[i + 3];
    const CameraAxes a0 = camera_axes(kp.thrust(i), psi0, &j0);
    const CameraAxes a1 = camera_axes(kp.thrust(i + 1), psi1, &j1);
    const Eigen::Index base = static_cast<Eigen::Index>(i) * max_per_pair_;
    auto v3_0 = v3_[0].head(n), v3_1 = v3_[1].head(n);
    auto dv3_0 = dv3_[0].head(n), dv3_1 = dv3_[1].head(n);
    auto dots = dots_.topRows(n);
    horizontal_factor(k, bearings_[0].middleCols(base, n), a0.n3, j0.dn3_dyaw, v3_0, dv3_0, dots);
    horizontal_factor(k, bearings_[1].middleCols(base, n), a1.n3, j1.dn3_dyaw, v3_1, dv3_1, dots);
    const auto c = c_.segment(base, n).array();
    total += (c * v3_0.array() * v3_1.array()).sum();
    if (!grad.empty()) {
      const double d0 = (c * dv3_0.array() * v3_1.array()).sum();
      const double d1 = (c * v3_0.array() * dv3_1.array()).sum();
      for (int m = 0; m < 3; ++m) {
        grad[i + m] -= w[m] * d0;
        grad[i + 1 + m] -= w[m] * d1;
      }
    }
  }
  return -total;
}

double YawCovisibilityTerm::covisibility(std::span<const double> yaw) const noexcept {
  const KnotPerception& kp = *knots_;
  double total = 0.0;
  for (int i = 0; i + 1 < kp.num_knots() && i + 1 < static_cast<int>(yaw.size()); ++i) {
    const CameraAxes a0 = camera_axes(kp.thrust(i), yaw[i]);
    const CameraAxes a1 = camera_axes(kp.thrust(i + 1), yaw[i + 1]);
    const std::span<const std::int32_t> ids = kp.pair_features(i);
    const auto sample = kp.pair_weights(i);
    for (std::size_t m = 0; m < ids.size(); ++m) {
      const Eigen::Vector3d& f = kp.feature(ids[m]);
      total += sample[static_cast<Eigen::Index>(m)] * visibility_factors(kp.params(), a0, kp.knot_position(i), f).v() *
               visibility_factors(kp.params(), a1, kp.knot_position(i + 1), f).v();
    }
  }
  return total;
}

}  // namespace apace

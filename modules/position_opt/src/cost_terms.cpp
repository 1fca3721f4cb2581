#include "apace/position_opt/cost_terms.hpp"

#include <algorithm>
#include <span>

#include "apace/bspline/uniform_bspline.hpp"

namespace apace {

double SmoothnessCost::do_evaluate(const ControlPointsView& q, double dt, ControlGradView& grad,
                                   double* grad_dt) const noexcept {
  const double cost = jerk_cost(std::span<const double>(q.data(), static_cast<size_t>(q.size())), 3, dt, grad.data());
  if (grad_dt != nullptr && dt > 0.0) *grad_dt += -5.0 * cost / dt;  // cost ~ 1 / dt^5
  return cost;
}

double CollisionCost::do_evaluate(const ControlPointsView& q, double dt, ControlGradView& grad,
                                  double* grad_dt) const noexcept {
  const int segments = static_cast<int>(q.cols()) - kSplineDegree;
  const bool held = prepared_dt_ > 0.0;
  const double sample_dt = (held ? prepared_dt_ : dt) / samples_;
  double cost = 0.0;
  Eigen::Vector3d dgrad;
  for (int k = 0; k < segments; ++k) {
    for (int s = 0; s < samples_; ++s) {
      const double u = static_cast<double>(s) / samples_;
      const Eigen::Vector4d w = basis_weights(u, 0);
      const Eigen::Vector3d p = q.middleCols<4>(k) * w;
      const double d = esdf_->distance_and_gradient(p, &dgrad);
      const double gap = clearance_m_ - d;
      if (gap <= 0.0) continue;
      cost += gap * gap * sample_dt;
      const Eigen::Vector3d dc_dp = -2.0 * gap * sample_dt * dgrad;
      for (int i = 0; i < 4; ++i) grad.col(k + i) += w[i] * dc_dp;
    }
  }
  // The final knot point (u = 1 of the last segment), which the loop above never reaches.
  if (segments > 0) {
    const Eigen::Vector3d w = knot_weights(0, dt);
    const int k = segments;
    const Eigen::Vector3d p = q.middleCols<3>(k) * w;
    const double d = esdf_->distance_and_gradient(p, &dgrad);
    const double gap = clearance_m_ - d;
    if (gap > 0.0) {
      cost += gap * gap * sample_dt;
      const Eigen::Vector3d dc_dp = -2.0 * gap * sample_dt * dgrad;
      for (int i = 0; i < 3; ++i) grad.col(k + i) += w[i] * dc_dp;
    }
  }
  if (grad_dt != nullptr && dt > 0.0 && !held) *grad_dt += cost / dt;  // the samples stay; their step scales
  return cost;
}

double FeasibilityCost::do_evaluate(const ControlPointsView& q, double dt, ControlGradView& grad,
                                    double* grad_dt) const noexcept {
  // Quadratic in the excess norm (not in the squared norms): a quartic penalty makes
  // L-BFGS's first line-search steps overshoot by orders of magnitude.
  // With Q fixed, |V| ~ 1 / dt and |A| ~ 1 / dt^2: d(excess^2)/d(dt) = -2 excess k |X| / dt.
  const int n = static_cast<int>(q.cols());
  double cost = 0.0, d_dt = 0.0;
  for (int i = 0; i + 1 < n; ++i) {
    const Eigen::Vector3d v = (q.col(i + 1) - q.col(i)) / dt;
    const double speed = v.norm();
    const double excess = speed - v_lim_;
    if (excess <= 0.0) continue;
    cost += excess * excess;
    d_dt -= 2.0 * excess * speed / dt;
    const Eigen::Vector3d dv = (2.0 * excess / (speed * dt)) * v;  // d/dQ_{i+1}; minus for Q_i
    grad.col(i + 1) += dv;
    grad.col(i) -= dv;
  }
  const double dt2 = dt * dt;
  for (int i = 0; i + 2 < n; ++i) {
    const Eigen::Vector3d a = (q.col(i + 2) - 2.0 * q.col(i + 1) + q.col(i)) / dt2;
    const double acc = a.norm();
    const double excess = acc - a_lim_;
    if (excess <= 0.0) continue;
    cost += excess * excess;
    d_dt -= 4.0 * excess * acc / dt;
    const Eigen::Vector3d da = (2.0 * excess / (acc * dt2)) * a;
    grad.col(i + 2) += da;
    grad.col(i + 1) -= 2.0 * da;
    grad.col(i) += da;
  }
  if (grad_dt != nullptr) *grad_dt += d_dt;
  return cost;
}

double TimeCost::do_evaluate(const ControlPointsView& q, double dt, ControlGradView& /*grad*/,
                             double* grad_dt) const noexcept {
  const double segments = static_cast<double>(std::max<Eigen::Index>(0, q.cols() - kSplineDegree));
  if (grad_dt != nullptr) *grad_dt += segments;
  return segments * dt;
}

}  // namespace apace

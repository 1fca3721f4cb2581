#include "apace/position_opt/position_optimizer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "apace/bspline/uniform_bspline.hpp"

namespace apace {

namespace {
constexpr int kFixedStart = 3;
constexpr int kFixedEnd = 3;
// The knot span's variable u maps to dt = dt0 exp(L tanh(u / L)): smooth, and bounded to
// [dt0 / 2, 2 dt0] so that no line-search step overflows the jerk's 1 / dt^5 (an unbounded
// log(dt) did, on L-BFGS's first step, which ended the run at its start) and the parallax
// sets, fixed at dt0 with a safety factor, stay valid.
constexpr double kMaxLogRatio = 0.69314718055994531;  // ln 2

double log_ratio_of(double u) noexcept { return kMaxLogRatio * std::tanh(u / kMaxLogRatio); }
}  // namespace

double CostBreakdown::total() const noexcept {
  double t = 0.0;
  for (int i = 0; i < count; ++i) t += weights[i] * values[i];
  return t;
}

Status PositionOptimizer::configure(int max_control_points) {
  if (max_control_points < kFixedStart + kFixedEnd + 1) {
    return make_error(ErrorCode::kInvalidArgument, "max_control_points must be >= 7");
  }
  max_ctrl_ = max_control_points;
  const auto size = static_cast<size_t>(3 * max_ctrl_);
  work_.assign(size, 0.0);
  grad_full_.assign(size, 0.0);
  term_grad_.assign(size, 0.0);
  x_.assign(size, 0.0);
  return minimizer_.configure(3 * max_ctrl_);
}

Status PositionOptimizer::add_term(PositionCostTerm* term, double weight) {
  if (num_terms_ >= kMaxPositionCostTerms) return make_error(ErrorCode::kCapacityExceeded, "too many cost terms");
  if (term == nullptr || !(weight >= 0.0)) return make_error(ErrorCode::kInvalidArgument, "bad cost term");
  terms_[num_terms_++] = {term, weight};
  return {};
}

bool PositionOptimizer::set_weight(int index, double weight) noexcept {
  if (index < 0 || index >= num_terms_ || !(weight >= 0.0)) return false;
  terms_[index].weight = weight;
  return true;
}

Status PositionOptimizer::bind(const Eigen::Matrix3Xd& ctrl, double dt) {
  const int n = static_cast<int>(ctrl.cols());
  if (max_ctrl_ == 0) return make_error(ErrorCode::kNotConfigured, "position optimizer not configured");
  if (n < kFixedStart + kFixedEnd + 1 || n > max_ctrl_) {
    return make_error(ErrorCode::kCapacityExceeded,
                      "spline has " + std::to_string(n) + " control points; allowed 7.." + std::to_string(max_ctrl_));
  }
  if (!(dt > 0.0)) return make_error(ErrorCode::kInvalidArgument, "knot span must be positive");
  n_ = n;
  dt_ = dt;
  dt0_ = dt;
  std::copy(ctrl.data(), ctrl.data() + 3 * n, work_.begin());
  const Eigen::Vector3d q0 = ctrl.col(0), q1 = ctrl.col(1), q2 = ctrl.col(2);
  start_p_ = (q0 + 4.0 * q1 + q2) / 6.0;
  start_v_ = (q2 - q0) / (2.0 * dt);
  start_a_ = (q0 - 2.0 * q1 + q2) / (dt * dt);
  return {};
}

bool PositionOptimizer::set_knot_span(double u) noexcept {
  const double dt = dt0_ * std::exp(log_ratio_of(u));
  if (!(dt > 0.0) || !std::isfinite(dt)) return false;
  dt_ = dt;
  Eigen::Matrix3d head;
  start_control_points<3>(start_p_, start_v_, start_a_, dt, &head);
  std::copy(head.data(), head.data() + 9, work_.begin());
  return true;
}

double PositionOptimizer::start_points_dt_gradient(const double* grad_full) const noexcept {
  // start_control_points(): Q1 = p - a dt^2 / 6, Q0,2 = Q1 -/+ v dt + a dt^2 / 2.
  const Eigen::Map<const Eigen::Matrix3d> g(grad_full);
  const Eigen::Vector3d a_dt = start_a_ * dt_;
  return g.col(0).dot(2.0 / 3.0 * a_dt - start_v_) + g.col(1).dot(-a_dt / 3.0) +
         g.col(2).dot(2.0 / 3.0 * a_dt + start_v_);
}

double PositionOptimizer::evaluate_full(double* grad_full, double* grad_dt) noexcept {
  const ControlPointsView q(work_.data(), 3, n_);
  ControlGradView g(grad_full, 3, n_);
  ControlGradView tg(term_grad_.data(), 3, n_);
  g.setZero();
  double total = 0.0;
  for (int i = 0; i < num_terms_; ++i) {
    if (terms_[i].weight == 0.0) continue;
    tg.setZero();
    double term_dt = 0.0;
    total += terms_[i].weight * terms_[i].term->evaluate(q, dt_, tg, grad_dt != nullptr ? &term_dt : nullptr);
    g += terms_[i].weight * tg;
    if (grad_dt != nullptr) *grad_dt += terms_[i].weight * term_dt;
  }
  return total;
}

double PositionOptimizer::FreeObjective::evaluate(std::span<const double> x, std::span<double> grad) {
  PositionOptimizer& o = *owner_;
  const auto num_ctrl = static_cast<std::size_t>(3 * (o.n_ - kFixedStart - kFixedEnd));
  std::copy(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(num_ctrl), o.work_.begin() + 3 * kFixedStart);
  if (o.variable_dt_ && !o.set_knot_span(x[num_ctrl])) {
    std::fill(grad.begin(), grad.end(), 0.0);
    return std::numeric_limits<double>::quiet_NaN();  // the minimizer's NaN guard ends the run at its best point
  }
  double grad_dt = 0.0;
  const double f = o.evaluate_full(o.grad_full_.data(), o.variable_dt_ ? &grad_dt : nullptr);
  if (!grad.empty()) {
    std::copy(o.grad_full_.begin() + 3 * kFixedStart, o.grad_full_.begin() + 3 * kFixedStart + num_ctrl,
              grad.begin());
    if (o.variable_dt_) {
      const double t = std::tanh(x[num_ctrl] / kMaxLogRatio);
      grad[num_ctrl] = (grad_dt + o.start_points_dt_gradient(o.grad_full_.data())) * o.dt_ * (1.0 - t * t);
    }
  }
  return f;
}

MinimizeResult PositionOptimizer::optimize(Eigen::Matrix3Xd& ctrl, double dt, const MinimizerBudget& budget,
                                           bool prepare_terms) {
  MinimizeResult result;
  if (!bind(ctrl, dt)) {
    result.reason = StopReason::kFailed;
    return result;
  }
  const ControlPointsView start(work_.data(), 3, n_);
  if (prepare_terms) {
    for (int i = 0; i < num_terms_; ++i) terms_[i].term->prepare(start, dt);
  }
  const int nfree = num_free_variables();
  const int num_ctrl = 3 * (n_ - kFixedStart - kFixedEnd);
  std::copy(work_.begin() + 3 * kFixedStart, work_.begin() + 3 * kFixedStart + num_ctrl, x_.begin());
  if (variable_dt_) x_[static_cast<std::size_t>(num_ctrl)] = 0.0;
  std::span<double> x(x_.data(), static_cast<size_t>(nfree));
  result = minimizer_.minimize(objective_, x, budget);
  // The minimizer leaves x at its best point; with a free span, rebuild that point's span and
  // start (a fixed span keeps the given start control points bit for bit).
  std::copy(x.begin(), x.begin() + num_ctrl, ctrl.data() + 3 * kFixedStart);
  if (variable_dt_) {
    if (!set_knot_span(x[static_cast<std::size_t>(num_ctrl)])) set_knot_span(0.0);
    std::copy(work_.begin(), work_.begin() + 3 * kFixedStart, ctrl.data());
  } else {
    dt_ = dt0_;
  }
  return result;
}

double PositionOptimizer::total_cost(const Eigen::Matrix3Xd& ctrl, double dt, Eigen::Matrix3Xd* grad) {
  if (!bind(ctrl, dt)) return 0.0;
  const double f = evaluate_full(grad_full_.data(), nullptr);
  if (grad != nullptr) {
    grad->resize(3, n_);
    std::copy(grad_full_.begin(), grad_full_.begin() + 3 * n_, grad->data());
  }
  return f;
}

CostBreakdown PositionOptimizer::breakdown(const Eigen::Matrix3Xd& ctrl, double dt) const {
  CostBreakdown b;
  const int n = static_cast<int>(ctrl.cols());
  Eigen::Matrix3Xd scratch = Eigen::Matrix3Xd::Zero(3, n);
  const ControlPointsView q(ctrl.data(), 3, n);
  ControlGradView g(scratch.data(), 3, n);
  for (int i = 0; i < num_terms_; ++i) {
    b.names[i] = terms_[i].term->name();
    b.weights[i] = terms_[i].weight;
    b.values[i] = terms_[i].term->evaluate(q, dt, g);
  }
  b.count = num_terms_;
  return b;
}

}  // namespace apace

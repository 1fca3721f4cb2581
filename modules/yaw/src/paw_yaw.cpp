#include "apace/yaw/paw_yaw.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "apace/yaw/yaw_optimizer.hpp"  // wrap_angle

namespace apace {

namespace {

constexpr int kFixedStart = 3;
constexpr double kMinBearing_m = 1e-6;

double sigmoid(double z) noexcept {
  if (z >= 0.0) return 1.0 / (1.0 + std::exp(-z));
  const double e = std::exp(z);
  return e / (1.0 + e);
}

}  // namespace

PawFrustum paw_frustum(const CameraAxes& axes, const CameraAxesJacobians& jac, const PawFovModel& fov) noexcept {
  const double sh = std::sin(0.5 * fov.hfov_rad), ch = std::cos(0.5 * fov.hfov_rad);
  const double sv = std::sin(0.5 * fov.vfov_rad), cv = std::cos(0.5 * fov.vfov_rad);
  PawFrustum f;
  f.m[0] = axes.n2;
  f.m[1] = sh * axes.n2 - ch * axes.n3;
  f.m[2] = sh * axes.n2 + ch * axes.n3;
  f.m[3] = sv * axes.n2 - cv * axes.n1;
  f.m[4] = sv * axes.n2 + cv * axes.n1;
  // n1 does not depend on yaw.
  f.dm_dyaw[0] = jac.dn2_dyaw;
  f.dm_dyaw[1] = sh * jac.dn2_dyaw - ch * jac.dn3_dyaw;
  f.dm_dyaw[2] = sh * jac.dn2_dyaw + ch * jac.dn3_dyaw;
  f.dm_dyaw[3] = sv * jac.dn2_dyaw;
  f.dm_dyaw[4] = sv * jac.dn2_dyaw;
  return f;
}

double paw_visibility(const PawFrustum& frustum, const Eigen::Vector3d& b, const PawFovModel& fov,
                      double* d_dyaw) noexcept {
  const double d = b.norm();
  if (!(d > kMinBearing_m)) {
    if (d_dyaw) *d_dyaw = 0.0;
    return 0.0;
  }
  const Eigen::Vector3d u = b / d;
  double vis = sigmoid(fov.kappa_depth * (fov.max_depth_m - d));
  double dlog = 0.0;  // d log(vis) / d yaw
  for (int q = 0; q < 5; ++q) {
    const double s = sigmoid(fov.kappa_plane * frustum.m[q].dot(u));
    vis *= s;
    if (d_dyaw) dlog += fov.kappa_plane * (1.0 - s) * frustum.dm_dyaw[q].dot(u);
  }
  if (d_dyaw) *d_dyaw = vis * dlog;
  return vis;
}

double paw_visibility(const Eigen::Vector3d& p, const Eigen::Vector3d& acc_mps2, double yaw_rad,
                      const Eigen::Vector3d& f, const PawFovModel& fov, double* d_dyaw) noexcept {
  CameraAxesJacobians jac;
  const CameraAxes axes = camera_axes(thrust_axis(acc_mps2), yaw_rad, &jac);
  return paw_visibility(paw_frustum(axes, jac, fov), f - p, fov, d_dyaw);
}

std::vector<double> velocity_yaw_guide(const PositionSpline& position, double start_yaw_rad, double max_step_rad,
                                       double min_speed_mps) {
  const int knots = position.num_knot_points();
  std::vector<double> guide(static_cast<size_t>(std::max(knots, 0)));
  double prev = start_yaw_rad;
  for (int k = 0; k < knots; ++k) {
    if (k > 0) {
      const Eigen::Vector3d v = position.knot(k, 1);
      if (v.head<2>().norm() >= min_speed_mps) {
        const double step = wrap_angle(std::atan2(v.y(), v.x()) - prev);
        prev += std::clamp(step, -max_step_rad, max_step_rad);
      }
    }
    guide[static_cast<size_t>(k)] = prev;
  }
  return guide;
}

Status PawYawOptimizer::configure(int max_control_points, const PawYawConfig& config) {
  n_ = 0;
  if (max_control_points < 4) return make_error(ErrorCode::kInvalidArgument, "yaw spline needs >= 4 control points");
  if (!(config.camera_rate_hz > 0.0) || !std::isfinite(config.camera_rate_hz)) {
    return make_error(ErrorCode::kInvalidArgument, "PAW camera rate must be > 0");
  }
  const PawFovModel& f = config.fov;
  if (!(f.hfov_rad > 0.0 && f.hfov_rad < M_PI) || !(f.vfov_rad > 0.0 && f.vfov_rad < M_PI) ||
      !(f.max_depth_m > 0.0) || !(f.kappa_plane > 0.0) || !(f.kappa_depth > 0.0)) {
    return make_error(ErrorCode::kInvalidArgument, "PAW field of view: angles in (0, pi), depth and gains > 0");
  }
  if (!(config.w_smooth >= 0.0) || !(config.w_rate >= 0.0) || !(config.w_covis >= 0.0)) {
    return make_error(ErrorCode::kInvalidArgument, "PAW weights must be >= 0");
  }
  if (!(config.rate_margin > 0.0 && config.rate_margin <= 1.0) || config.rate_restarts < 0) {
    return make_error(ErrorCode::kInvalidArgument, "PAW rate margin must be in (0, 1], restarts >= 0");
  }
  max_ctrl_ = max_control_points;
  config_ = config;
  const auto n = static_cast<size_t>(max_ctrl_);
  init_.assign(n, 0.0);
  work_.assign(n, 0.0);
  scratch_.assign(n, 0.0);
  grad_all_.assign(n, 0.0);
  free_.assign(n, 0.0);
  return minimizer_.configure(max_ctrl_);
}

Status PawYawOptimizer::set_problem(const PawYawProblem& problem) {
  n_ = 0;
  if (max_ctrl_ == 0) return make_error(ErrorCode::kNotConfigured, "PAW yaw optimizer not configured");
  if (problem.position == nullptr || problem.position->empty()) {
    return make_error(ErrorCode::kInvalidArgument, "PAW needs a position spline");
  }
  const PositionSpline& pos = *problem.position;
  const int n = pos.num_control_points();
  if (n > max_ctrl_) {
    return make_error(ErrorCode::kCapacityExceeded, "yaw spline with " + std::to_string(n) + " control points");
  }
  if (!(pos.dt() > 0.0) || !std::isfinite(pos.dt())) {
    return make_error(ErrorCode::kInvalidArgument, "knot span must be positive");
  }
  if (!std::isfinite(problem.start_yaw_rad) || !std::isfinite(problem.start_yaw_rate_radps) ||
      !std::isfinite(problem.yaw_rate_max_radps) || !(problem.yaw_rate_max_radps > 0.0)) {
    return make_error(ErrorCode::kInvalidArgument, "PAW start yaw/rate must be finite and the yaw-rate limit > 0");
  }
  for (const Eigen::Vector3d& f : problem.landmarks) {
    if (!f.allFinite()) return make_error(ErrorCode::kInvalidArgument, "PAW landmark is not finite");
  }
  dt_ = pos.dt();
  rate_limit_ = config_.rate_margin * problem.yaw_rate_max_radps;
  rate_max_ = problem.yaw_rate_max_radps;
  w_rate_ = config_.w_rate;
  landmarks_ = problem.landmarks;

  // Frames every 1 / camera_rate s over the whole trajectory.
  const double duration = pos.duration();
  const auto frames = static_cast<size_t>(std::floor(duration * config_.camera_rate_hz + 1e-9)) + 1;
  frames_.resize(frames);
  frame_grad_.resize(frames);
  for (size_t k = 0; k < frames; ++k) {
    const double t = std::min(static_cast<double>(k) / config_.camera_rate_hz, duration);
    Frame& fr = frames_[k];
    fr.p = pos.position(t);
    fr.n1 = thrust_axis(pos.acceleration(t));
    const SplineSegment seg = locate_segment(t, dt_, pos.num_segments());
    fr.segment = seg.k;
    fr.w = basis_weights(seg.u, 0);
  }
  const size_t nl = landmarks_.size();
  vis_prev_.resize(nl);
  dvis_prev_.resize(nl);
  vis_cur_.resize(nl);
  dvis_cur_.resize(nl);

  // Initial guess: the velocity-direction yaw at the knots as control points (as YawOptimizer
  // does with its guide), then the fixed start.
  const std::vector<double> guide =
      velocity_yaw_guide(pos, problem.start_yaw_rad, rate_limit_ * dt_);
  for (int i = 0; i < n; ++i) init_[static_cast<size_t>(i)] = guide[static_cast<size_t>(std::clamp(i - 1, 0, n - 3))];
  Eigen::Matrix<double, 1, 3> head;
  start_control_points<1>(Eigen::Matrix<double, 1, 1>(problem.start_yaw_rad),
                          Eigen::Matrix<double, 1, 1>(problem.start_yaw_rate_radps), Eigen::Matrix<double, 1, 1>(0.0),
                          dt_, &head);
  for (int i = 0; i < kFixedStart; ++i) init_[static_cast<size_t>(i)] = head[i];
  n_ = n;
  return {};
}

double PawYawOptimizer::covisibility(std::span<const double> xi, std::span<double> grad) noexcept {
  const bool want_grad = !grad.empty();
  if (want_grad) std::fill(grad.begin(), grad.end(), 0.0);
  const size_t nl = landmarks_.size();
  const size_t frames = frames_.size();
  if (n_ == 0 || static_cast<int>(xi.size()) < n_) return 0.0;
  std::fill(frame_grad_.begin(), frame_grad_.end(), 0.0);
  double total = 0.0;
  for (size_t k = 0; k < frames; ++k) {
    const Frame& fr = frames_[k];
    const auto s = static_cast<size_t>(fr.segment);
    const double yaw = fr.w[0] * xi[s] + fr.w[1] * xi[s + 1] + fr.w[2] * xi[s + 2] + fr.w[3] * xi[s + 3];
    CameraAxesJacobians jac;
    const CameraAxes axes = camera_axes(fr.n1, yaw, &jac);
    const PawFrustum frustum = paw_frustum(axes, jac, config_.fov);
    for (size_t j = 0; j < nl; ++j) {
      vis_cur_[j] = paw_visibility(frustum, landmarks_[j] - fr.p, config_.fov, want_grad ? &dvis_cur_[j] : nullptr);
    }
    if (k > 0) {
      double pair = 0.0, g_prev = 0.0, g_cur = 0.0;
      for (size_t j = 0; j < nl; ++j) {
        pair += vis_prev_[j] * vis_cur_[j];
        if (want_grad) {
          g_prev += dvis_prev_[j] * vis_cur_[j];
          g_cur += vis_prev_[j] * dvis_cur_[j];
        }
      }
      total += pair;
      frame_grad_[k - 1] += g_prev;
      frame_grad_[k] += g_cur;
    }
    vis_prev_.swap(vis_cur_);
    dvis_prev_.swap(dvis_cur_);
  }
  if (want_grad) {
    for (size_t k = 0; k < frames; ++k) {
      const Frame& fr = frames_[k];
      const auto s = static_cast<size_t>(fr.segment);
      for (size_t i = 0; i < 4; ++i) grad[s + i] += fr.w[static_cast<Eigen::Index>(i)] * frame_grad_[k];
    }
  }
  return total;
}

double PawYawOptimizer::cost(std::span<const double> xi, std::span<double> grad) noexcept {
  const int n = n_;
  if (n == 0 || static_cast<int>(xi.size()) < n) return 0.0;
  xi = xi.first(static_cast<size_t>(n));
  double* g = grad.empty() ? nullptr : grad.data();
  std::span<double> cov_grad(scratch_.data(), g ? static_cast<size_t>(n) : 0);
  const double cov = config_.w_covis > 0.0 ? covisibility(xi, cov_grad) : 0.0;
  if (g) {
    std::fill(grad.begin(), grad.end(), 0.0);
    for (int i = 0; i < n; ++i) g[i] = -config_.w_covis * cov_grad[static_cast<size_t>(i)];
  }
  double total = -config_.w_covis * cov;

  // Smoothness: jerk_cost adds its gradient; scale it by w_smooth through a scratch pass.
  if (config_.w_smooth > 0.0) {
    if (g) {
      std::span<double> jg(scratch_.data(), static_cast<size_t>(n));
      std::fill(jg.begin(), jg.end(), 0.0);
      total += config_.w_smooth * jerk_cost(xi, 1, dt_, jg.data());
      for (int i = 0; i < n; ++i) g[i] += config_.w_smooth * jg[static_cast<size_t>(i)];
    } else {
      total += config_.w_smooth * jerk_cost(xi, 1, dt_, nullptr);
    }
  }

  for (int i = 0; i + 1 < n; ++i) {
    const double rate = (xi[static_cast<size_t>(i) + 1] - xi[static_cast<size_t>(i)]) / dt_;
    const double excess = std::abs(rate) - rate_limit_;
    if (excess <= 0.0) continue;
    total += w_rate_ * excess * excess;
    if (g) {
      const double d = w_rate_ * 2.0 * excess * std::copysign(1.0, rate) / dt_;
      g[i + 1] += d;
      g[i] -= d;
    }
  }
  return total;
}

class PawYawOptimizer::FreeObjective final : public Objective {
 public:
  explicit FreeObjective(PawYawOptimizer* owner) : o_(owner) {}
  double evaluate(std::span<const double> x, std::span<double> grad) override {
    const auto n = static_cast<size_t>(o_->n_);
    std::copy(x.begin(), x.end(), o_->work_.begin() + kFixedStart);
    std::span<const double> xi(o_->work_.data(), n);
    std::span<double> full(o_->grad_all_.data(), grad.empty() ? 0 : n);
    const double f = o_->cost(xi, full);
    if (!grad.empty()) std::copy(full.begin() + kFixedStart, full.begin() + kFixedStart + grad.size(), grad.begin());
    return f;
  }

 private:
  PawYawOptimizer* o_;
};

Result<PawYawResult> PawYawOptimizer::optimize(const PawYawProblem& problem, YawSpline* spline) {
  if (spline == nullptr) return make_error(ErrorCode::kInvalidArgument, "PAW needs an output spline");
  if (auto s = set_problem(problem); !s) return Unexpected<Error>{s.error()};
  const auto n = static_cast<size_t>(n_);
  PawYawResult result;
  result.frames = num_frames();
  result.landmarks = static_cast<int>(landmarks_.size());

  std::copy(init_.begin(), init_.begin() + static_cast<std::ptrdiff_t>(n), work_.begin());
  result.initial_covisibility = covisibility(std::span<const double>(work_.data(), n), {});

  // L-BFGS from the initial guess; if the soft rate penalty still lets a rate control point
  // exceed the true limit, re-run from the result with a 10x stiffer penalty (at most
  // config.rate_restarts times, each with the full budget).
  const size_t nfree = n - kFixedStart;
  std::copy(init_.begin() + kFixedStart, init_.begin() + static_cast<std::ptrdiff_t>(n), free_.begin());
  std::span<double> x(free_.data(), nfree);
  std::copy(init_.begin(), init_.begin() + kFixedStart, work_.begin());
  const std::span<const double> xi(work_.data(), n);
  FreeObjective objective(this);
  const double total_time_s = config_.budget.max_time_s;
  double spent_s = 0.0;
  for (int attempt = 0;; ++attempt) {
    MinimizerBudget budget = config_.budget;
    if (total_time_s > 0.0) budget.max_time_s = total_time_s - spent_s;
    const MinimizeResult r = minimizer_.minimize(objective, x, budget);
    spent_s += r.time_s;
    if (attempt == 0) result.minimizer = r;
    result.minimizer.reason = r.reason;
    result.minimizer.best_cost = r.best_cost;
    result.minimizer.nlopt_code = r.nlopt_code;
    if (attempt > 0) {
      result.minimizer.evaluations += r.evaluations;
      result.minimizer.time_s += r.time_s;
      result.minimizer.restarts += r.restarts;
    }
    std::copy(x.begin(), x.end(), work_.begin() + kFixedStart);
    result.max_rate_ctrl_radps = 0.0;
    for (size_t i = 0; i + 1 < n; ++i) {
      result.max_rate_ctrl_radps = std::max(result.max_rate_ctrl_radps, std::abs(xi[i + 1] - xi[i]) / dt_);
    }
    if (result.max_rate_ctrl_radps <= rate_max_ || attempt >= config_.rate_restarts) break;
    if (total_time_s > 0.0 && spent_s >= total_time_s) {
      result.minimizer.reason = StopReason::kTimeBudget;
      break;
    }
    w_rate_ *= 10.0;
    ++result.rate_restarts;
  }
  w_rate_ = config_.w_rate;
  result.final_covisibility = covisibility(xi, {});
  YawSpline::ControlPoints ctrl(1, static_cast<Eigen::Index>(n));
  for (size_t i = 0; i < n; ++i) ctrl(0, static_cast<Eigen::Index>(i)) = xi[i];
  *spline = YawSpline(std::move(ctrl), dt_);
  return result;
}

}  // namespace apace

#include "apace/perception_cost/parallax_cost.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "apace/visibility/angles.hpp"
#include "knot_states.hpp"

namespace apace {
namespace {

// The pair sets keep features within twice the radius inside which the parallax threshold
// can be exceeded at the initial knots: the optimizer moves the knots while the sets stay.
constexpr double kParallaxSafety = 2.0;

// w = v1'(theta1) = sigmoid(k1' (sin theta1 - sin alpha1')) for a unit thrust axis n1 and
// bearing b, with sin theta1 = |n1 x b| / |b| (0 for b = 0).
double parallax_weight(double k1_para, double sin_alpha1_para, const Eigen::Vector3d& n1,
                       const Eigen::Vector3d& b) noexcept {
  const double bn = b.norm();
  const double sin_theta1 = bn > 0.0 ? n1.cross(b).norm() / bn : 0.0;
  return 1.0 / (1.0 + std::exp(-k1_para * (sin_theta1 - sin_alpha1_para)));
}

}  // namespace

Status ParallaxCost::configure(const FeatureCloud* cloud, const VisibilityParams& params,
                               const PerceptionCostConfig& cfg, const LineOfSight* line_of_sight) {
  if (Status s = validate(cfg, params); !s) return s;
  if (Status s = sets_.configure(cloud, params.depth_m, cfg.max_knots, cfg.max_features_per_pair, line_of_sight); !s) {
    return s;
  }
  sets_.restrict_to_parallax(cfg.camera_rate_hz * cfg.rho_max_rad, kParallaxSafety);
  cfg_ = cfg;
  prepare_error_ = ErrorCode::kNotConfigured;
  params_ = params;
  sin_alpha1_para_ = std::sin(params.alpha1_para_rad);
  weights_.assign(sets_.capacity(), 0.0);
  return {};
}

Status ParallaxCost::prepare(const Eigen::Matrix3Xd& ctrl, double dt) {
  return sets_.describe(prepare_impl(ctrl, dt), ctrl.cols());
}

void ParallaxCost::prepare(const ControlPointsView& q, double dt) noexcept { prepare_impl(q, dt); }

ErrorCode ParallaxCost::prepare_impl(const Eigen::Ref<const Eigen::Matrix3Xd>& ctrl, double dt) noexcept {
  prepare_error_ = sets_.try_prepare(ctrl, dt);
  if (prepare_error_ != ErrorCode::kOk) return prepare_error_;
  const std::span<const Eigen::Vector3d> pts = sets_.cloud()->points();
  const detail::KnotWeights w(dt);
  for (int i = 0; i < sets_.num_pairs(); ++i) {
    const detail::KnotState s0 = detail::knot_state(ctrl, i, w);
    const std::span<const std::int32_t> ids = sets_.features(i);
    double* out = weights_.data() + sets_.slot(i);
    for (std::size_t k = 0; k < ids.size(); ++k) {
      out[k] = parallax_weight(params_.k1_para, sin_alpha1_para_, s0.n1, pts[static_cast<std::size_t>(ids[k])] - s0.p);
    }
  }
  return ErrorCode::kOk;
}

std::span<const double> ParallaxCost::weights(int pair) const noexcept {
  const std::span<const std::int32_t> ids = sets_.features(pair);
  if (ids.empty()) return {};
  return {weights_.data() + sets_.slot(pair), ids.size()};
}

double ParallaxCost::do_evaluate(const ControlPointsView& q, double dt, ControlGradView& grad,
                                 double* grad_dt) const noexcept {
  if (!sets_.configured() || !(dt > 0.0)) return 0.0;
  const int pairs = std::min(sets_.num_pairs(), static_cast<int>(q.cols()) - kSplineDegree);
  const std::span<const Eigen::Vector3d> pts = sets_.cloud()->points();
  const detail::KnotWeights w(dt);
  const double thr = threshold_rad(dt);
  const double cos_thr = std::cos(thr);
  if (!(thr < std::numbers::pi)) return 0.0;  // no angle exceeds pi
  double cost = 0.0, d_thr = 0.0;  // d_thr: dcost / d rho_thr (the knots do not move with dt)
  for (int i = 0; i < pairs; ++i) {
    const std::span<const std::int32_t> ids = sets_.features(i);
    if (ids.empty()) continue;
    const double* frozen = weights_.data() + sets_.slot(i);
    const double* sample = sets_.weights(i).data();
    const Eigen::Vector3d p0 = q.middleCols<3>(i) * w.pos;
    const Eigen::Vector3d p1 = q.middleCols<3>(i + 1) * w.pos;
    const Eigen::Vector3d n1 = cfg_.refresh_parallax_weights
                                   ? thrust_axis(q.middleCols<3>(i) * w.acc)
                                   : Eigen::Vector3d::UnitZ();  // unused with frozen weights
    double sum = 0.0, csum = 0.0;
    Eigen::Vector3d gp0 = Eigen::Vector3d::Zero(), gp1 = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < ids.size(); ++k) {
      const Eigen::Vector3d& f = pts[static_cast<std::size_t>(ids[k])];
      // Cheap test first (most parallax angles stay below the threshold): rho > thr iff
      // u . w < cos(thr) |u| |w| with u = P_i - f, w = P_i+1 - f (thr in (0, pi)).
      const Eigen::Vector3d u = p0 - f, v = p1 - f;
      if (!(u.dot(v) < cos_thr * std::sqrt(u.squaredNorm() * v.squaredNorm()))) continue;
      Eigen::Vector3d d0, d1;
      const double rho = parallax_angle(p0, p1, f, &d0, &d1);
      if (!(rho > thr)) continue;
      const double weight =
          sample[k] *
          (cfg_.refresh_parallax_weights ? parallax_weight(params_.k1_para, sin_alpha1_para_, n1, f - p0) : frozen[k]);
      const double e = rho - thr;
      sum += weight * cfg_.a2 * e * e;
      const double c = weight * 2.0 * cfg_.a2 * e;  // d(w h) / d rho with w held constant
      gp0 += c * d0;
      gp1 += c * d1;
      csum += c;
    }
    if (sum == 0.0) continue;
    const double scale = sets_.pair_scale(i, cfg_.sum);
    cost += scale * sum;
    d_thr -= scale * csum;
    detail::scatter_point_gradient(grad, i, w, scale * gp0);
    detail::scatter_point_gradient(grad, i + 1, w, scale * gp1);
  }
  if (grad_dt != nullptr) *grad_dt += d_thr * cfg_.camera_rate_hz * cfg_.rho_max_rad;
  return cost;
}

}  // namespace apace

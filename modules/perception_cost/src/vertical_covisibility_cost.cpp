#include "apace/perception_cost/vertical_covisibility_cost.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "knot_states.hpp"

namespace apace {
namespace {

// g(theta) and dg/dtheta: quadratic outside the vertically visible band [lower, upper].
double band_potential(double theta, double lower, double upper, double a1, double* dg) noexcept {
  double e = 0.0;
  if (theta > upper) {
    e = theta - upper;
  } else if (theta < lower) {
    e = theta - lower;
  }
  *dg = 2.0 * a1 * e;
  return a1 * e * e;
}

// vertical_angle_unit() (same value up to rounding, same gradients) for a bearing the band
// test put outside the band, so usually away from theta1 = pi / 2: there atan(y / |x|) is as
// accurate as atan2(y, x) and about twice as fast.
inline double outside_angle(const Eigen::Vector3d& n1, const Eigen::Vector3d& b, Eigen::Vector3d* d_n1,
                            Eigen::Vector3d* d_b) noexcept {
  const double x = n1.x() * b.x() + n1.y() * b.y() + n1.z() * b.z();
  const double cx = n1.y() * b.z() - n1.z() * b.y();
  const double cy = n1.z() * b.x() - n1.x() * b.z();
  const double cz = n1.x() * b.y() - n1.y() * b.x();
  const double y = std::sqrt(cx * cx + cy * cy + cz * cz);
  const double b2 = b.x() * b.x() + b.y() * b.y() + b.z() * b.z();
  if (y > 0.0 && b2 > 0.0) {
    const double inv_y = 1.0 / y;
    *d_n1 = (x * n1 - b) * inv_y;
    *d_b = (x / b2 * b - n1) * inv_y;
  } else {
    d_n1->setZero();
    d_b->setZero();
  }
  if (y == 0.0 && x == 0.0) return std::atan2(y, x);  // b = 0 (signed zeros as atan2)
  const double phi = std::atan(y / std::abs(x));       // in [0, pi/2]; y >= 0
  return x < 0.0 ? std::numbers::pi - phi : phi;
}

std::size_t to_size(std::int64_t v) noexcept { return static_cast<std::size_t>(v); }

}  // namespace

Status VerticalCovisibilityCost::configure(const FeatureCloud* cloud, const VisibilityParams& params,
                                           const PerceptionCostConfig& cfg, const LineOfSight* line_of_sight) {
  if (Status s = validate(cfg, params); !s) return s;
  if (Status s = sets_.configure(cloud, params.depth_m, cfg.max_knots, cfg.max_features_per_pair, line_of_sight); !s) {
    return s;
  }
  cfg_ = cfg;
  prepare_error_ = ErrorCode::kNotConfigured;
  lower_ = params.alpha1_rad;                     // (pi - vfov) / 2
  upper_ = std::numbers::pi - params.alpha1_rad;  // (pi + vfov) / 2
  sin2_lower_ = std::sin(lower_) * std::sin(lower_);
  // |U_k| <= min(|J_k-1| + |J_k|, cloud size), so the union entries over all knots are bounded
  // by both 2 x the pair capacity and max_knots x the cloud size.
  const std::size_t knots = static_cast<std::size_t>(cfg.max_knots);
  const std::size_t union_capacity = std::min(2 * sets_.capacity(), knots * cloud->size());
  knot_begin_.assign(knots + 1, 0);
  ux_.assign(union_capacity, 0.0);
  uy_.assign(union_capacity, 0.0);
  uz_.assign(union_capacity, 0.0);
  in_first_.assign(sets_.capacity(), 0);
  in_second_.assign(sets_.capacity(), 0);
  scratch_.g.assign(union_capacity, 0.0);
  scratch_.dg.assign(union_capacity, 0.0);
  scratch_.coef.assign(union_capacity, 0.0);
  scratch_.out.assign(union_capacity, 0);
  scratch_.dn.assign(union_capacity, Eigen::Vector3d::Zero());
  scratch_.db.assign(union_capacity, Eigen::Vector3d::Zero());
  scratch_.num_out.assign(knots, 0);
  scratch_.dn1_da.assign(knots, Eigen::Matrix3d::Zero());
  return {};
}

ErrorCode VerticalCovisibilityCost::prepare_impl(const Eigen::Ref<const Eigen::Matrix3Xd>& ctrl, double dt) noexcept {
  prepare_error_ = sets_.try_prepare(ctrl, dt);
  if (prepare_error_ == ErrorCode::kOk) build_knot_sets();
  return prepare_error_;
}

// Merges J_k-1 and J_k (both sorted by feature index) into U_k for every knot k.
void VerticalCovisibilityCost::build_knot_sets() noexcept {
  const std::span<const Eigen::Vector3d> pts = sets_.cloud()->points();
  const int pairs = sets_.num_pairs();
  std::int32_t size = 0;
  for (int k = 0; k <= pairs; ++k) {
    knot_begin_[static_cast<std::size_t>(k)] = size;
    const std::span<const std::int32_t> a = sets_.features(k - 1);  // empty for k = 0
    const std::span<const std::int32_t> b = sets_.features(k);      // empty for k = pairs
    std::int32_t* pos_a = k > 0 ? in_second_.data() + sets_.slot(k - 1) : nullptr;
    std::int32_t* pos_b = k < pairs ? in_first_.data() + sets_.slot(k) : nullptr;
    std::size_t ia = 0, ib = 0;
    std::int32_t local = 0;
    while (ia < a.size() || ib < b.size()) {
      std::int32_t j;
      if (ib == b.size() || (ia < a.size() && a[ia] < b[ib])) {
        j = a[ia];
        pos_a[ia++] = local;
      } else if (ia == a.size() || b[ib] < a[ia]) {
        j = b[ib];
        pos_b[ib++] = local;
      } else {  // in both
        j = a[ia];
        pos_a[ia++] = local;
        pos_b[ib++] = local;
      }
      const Eigen::Vector3d& f = pts[static_cast<std::size_t>(j)];
      const std::size_t e = to_size(size + local);
      ux_[e] = f.x();
      uy_[e] = f.y();
      uz_[e] = f.z();
      ++local;
    }
    size += local;
  }
  knot_begin_[static_cast<std::size_t>(pairs + 1)] = size;
}

Status VerticalCovisibilityCost::prepare(const Eigen::Matrix3Xd& ctrl, double dt) {
  return sets_.describe(prepare_impl(ctrl, dt), ctrl.cols());
}

void VerticalCovisibilityCost::prepare(const ControlPointsView& q, double dt) noexcept { prepare_impl(q, dt); }

double VerticalCovisibilityCost::do_evaluate(const ControlPointsView& q, double dt, ControlGradView& grad,
                                             double* grad_dt) const noexcept {
  if (!sets_.configured() || !(dt > 0.0)) return 0.0;
  const int pairs = std::min(sets_.num_pairs(), static_cast<int>(q.cols()) - kSplineDegree);
  if (pairs <= 0) return 0.0;
  const detail::KnotWeights w(dt);
  Scratch& s = scratch_;

  // 1. Per knot k = 0 .. pairs and feature of U_k: g(theta1(k, j)), dg and the angle's
  // gradients. Cheap band test first (most features are inside the band): theta1 lies in
  // [lower, pi - lower] iff |n1 x b|^2 >= sin^2(lower) |b|^2 for unit n1. A feature at the
  // knot point (b = 0) counts as outside, as vertical_angle() gives it theta1 = 0.
  for (int k = 0; k <= pairs; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    const std::size_t begin = to_size(knot_begin_[kk]);
    const auto n = static_cast<std::int32_t>(knot_begin_[kk + 1] - knot_begin_[kk]);
    s.num_out[kk] = 0;
    if (n == 0) continue;
    const detail::KnotState st = detail::knot_state(q, k, w);
    s.dn1_da[kk] = st.dn1_da;
    const double px = st.p.x(), py = st.p.y(), pz = st.p.z();
    const double nx = st.n1.x(), ny = st.n1.y(), nz = st.n1.z();
    const double* fx = ux_.data() + begin;
    const double* fy = uy_.data() + begin;
    const double* fz = uz_.data() + begin;
    double* g = s.g.data() + begin;
    double* dg = s.dg.data() + begin;
    double* coef = s.coef.data() + begin;
    std::int32_t* out = s.out.data() + begin;
    std::int32_t num_out = 0;
    for (std::int32_t u = 0; u < n; ++u) {  // branch-free: the outcome is unpredictable
      const auto uu = static_cast<std::size_t>(u);
      const double bx = fx[uu] - px, by = fy[uu] - py, bz = fz[uu] - pz;
      const double cx = ny * bz - nz * by, cy = nz * bx - nx * bz, cz = nx * by - ny * bx;
      const double b2 = bx * bx + by * by + bz * bz;
      const bool inside = b2 > 0.0 && cx * cx + cy * cy + cz * cz >= sin2_lower_ * b2;
      out[num_out] = u;
      num_out += inside ? 0 : 1;
      g[uu] = 0.0;
      dg[uu] = 0.0;
      coef[uu] = 0.0;
    }
    s.num_out[kk] = num_out;
    Eigen::Vector3d* dn = s.dn.data() + begin;
    Eigen::Vector3d* db = s.db.data() + begin;
    for (std::int32_t t = 0; t < num_out; ++t) {
      const auto tt = static_cast<std::size_t>(t);
      const auto uu = static_cast<std::size_t>(out[tt]);
      const Eigen::Vector3d b(fx[uu] - px, fy[uu] - py, fz[uu] - pz);
      const double theta = outside_angle(st.n1, b, &dn[tt], &db[tt]);
      g[uu] = band_potential(theta, lower_, upper_, cfg_.a1, &dg[uu]);
    }
  }

  // 2. Per pair: h = (1 + g0)(1 + g1) - 1 over J_i (0 exactly where both g are 0), and the
  // summed dcost / dtheta1 of every knot entry. As in the per-pair definition, a pair whose
  // sum is exactly 0 contributes no gradient.
  double cost = 0.0;
  for (int i = 0; i < pairs; ++i) {
    const std::span<const std::int32_t> ids = sets_.features(i);
    if (ids.empty()) continue;
    const std::size_t b0 = to_size(knot_begin_[static_cast<std::size_t>(i)]);
    const std::size_t b1 = to_size(knot_begin_[static_cast<std::size_t>(i + 1)]);
    const double* g0 = s.g.data() + b0;
    const double* g1 = s.g.data() + b1;
    const std::int32_t* pos0 = in_first_.data() + sets_.slot(i);
    const std::int32_t* pos1 = in_second_.data() + sets_.slot(i);
    const double* wts = sets_.weights(i).data();
    double sum = 0.0;
    for (std::size_t m = 0; m < ids.size(); ++m) {
      sum += wts[m] * ((1.0 + g0[pos0[m]]) * (1.0 + g1[pos1[m]]) - 1.0);
    }
    const double scale = sets_.pair_scale(i, cfg_.sum);
    cost += scale * sum;
    if (sum == 0.0) continue;
    const double* dg0 = s.dg.data() + b0;
    const double* dg1 = s.dg.data() + b1;
    double* c0 = s.coef.data() + b0;
    double* c1 = s.coef.data() + b1;
    for (std::size_t m = 0; m < ids.size(); ++m) {
      const auto e0 = static_cast<std::size_t>(pos0[m]), e1 = static_cast<std::size_t>(pos1[m]);
      const double sw = scale * wts[m];
      c0[e0] += sw * (dg0[e0] * (1.0 + g1[e1]));  // dh / d theta1(i, j)
      c1[e1] += sw * (dg1[e1] * (1.0 + g0[e0]));  // dh / d theta1(i+1, j)
    }
  }

  // 3. Per knot: the gradient w.r.t. P_k and n1(k) (b = f - P), scattered once. With the
  // control points fixed, P_k does not depend on dt and A_k ~ 1 / dt^2.
  double d_dt = 0.0;
  for (int k = 0; k <= pairs; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    const std::int32_t num_out = s.num_out[kk];
    if (num_out == 0) continue;
    const std::size_t begin = to_size(knot_begin_[kk]);
    const std::int32_t* out = s.out.data() + begin;
    const double* coef = s.coef.data() + begin;
    const Eigen::Vector3d* dn = s.dn.data() + begin;
    const Eigen::Vector3d* db = s.db.data() + begin;
    Eigen::Vector3d gp = Eigen::Vector3d::Zero(), gn = Eigen::Vector3d::Zero();
    for (std::int32_t t = 0; t < num_out; ++t) {
      const auto tt = static_cast<std::size_t>(t);
      const double c = coef[static_cast<std::size_t>(out[tt])];
      gn += c * dn[tt];
      gp -= c * db[tt];
    }
    const Eigen::Vector3d d_a = s.dn1_da[kk].transpose() * gn;
    for (int m = 0; m < 3; ++m) grad.col(k + m) += w.pos[m] * gp + w.acc[m] * d_a;
    if (grad_dt != nullptr) d_dt += d_a.dot(q.middleCols<3>(k) * w.acc) * (-2.0 / dt);
  }
  if (grad_dt != nullptr) *grad_dt += d_dt;
  return cost;
}

}  // namespace apace

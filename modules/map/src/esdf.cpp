#include "apace/map/esdf.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace apace {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

constexpr std::int32_t kNoSite = std::numeric_limits<std::int32_t>::max();

// Scratch buffers for the 1-D transforms, sized once for the longest padded axis. Squared
// distances in voxels are integers, so the transform runs in exact integer arithmetic.
struct LineScratch {
  std::vector<std::int32_t> f_pos, f_neg;  // inputs (kNoSite = not a site)
  std::vector<std::int32_t> d_pos, d_neg;  // outputs (kNoSite when the line has no site)
  std::vector<int> v;                      // parabola apexes of the lower envelope
  std::vector<std::int64_t> z_num, z_den;  // envelope boundaries as fractions, den > 0
  explicit LineScratch(int n)
      : f_pos(static_cast<std::size_t>(n)), f_neg(static_cast<std::size_t>(n)),
        d_pos(static_cast<std::size_t>(n)), d_neg(static_cast<std::size_t>(n)),
        v(static_cast<std::size_t>(n)), z_num(static_cast<std::size_t>(n) + 1),
        z_den(static_cast<std::size_t>(n) + 1) {}
};

// Felzenszwalb-Huttenlocher: d[q] = min_p (q - p)^2 + f[p] over the sites (f != kNoSite).
// The boundary between parabolas p < q is s = ((f[q] + q^2) - (f[p] + p^2)) / (2 (q - p)),
// kept as a fraction and compared by cross-multiplication (exact, no division).
void lower_envelope_1d(const std::int32_t* f, std::int32_t* d, LineScratch& s, int n) {
  int* v = s.v.data();
  std::int64_t* zn = s.z_num.data();
  std::int64_t* zd = s.z_den.data();
  int k = -1;  // index of the last envelope parabola; boundary k lies left of parabola k
  for (int q = 0; q < n; ++q) {
    if (f[q] == kNoSite) continue;
    const std::int64_t fq = static_cast<std::int64_t>(f[q]) + static_cast<std::int64_t>(q) * q;
    std::int64_t num = 0;
    std::int64_t den = 1;
    while (k >= 0) {
      const int p = v[k];
      num = fq - (static_cast<std::int64_t>(f[p]) + static_cast<std::int64_t>(p) * p);
      den = 2 * static_cast<std::int64_t>(q - p);
      // Keep parabola k when the new boundary lies right of its left boundary (k = 0: -inf).
      if (k == 0 || num * zd[k] > zn[k] * den) break;
      --k;
    }
    ++k;
    v[k] = q;
    zn[k] = num;
    zd[k] = den;
  }
  if (k < 0) {
    std::fill(d, d + n, kNoSite);
    return;
  }
  int e = 0;
  for (int q = 0; q < n; ++q) {
    while (e < k && zn[e + 1] < static_cast<std::int64_t>(q) * zd[e + 1]) ++e;
    const int dq = q - v[e];
    d[q] = dq * dq + f[v[e]];
  }
}

// The build keeps ONE signed buffer of squared distances (in voxels): a free voxel holds
// +(squared distance to the nearest occupied site so far, >= 1), an occupied voxel holds
// -(squared distance to the nearest free site so far, or kInf). Each voxel is a site (value 0)
// of the other transform, so the two transforms never need a separate buffer.
//
// Runs both 1-D transforms along one axis for every line of that axis. `stride` is the element
// step along the axis; consecutive lines are adjacent in memory (good cache reuse).
void transform_axis(float* data, int n_axis, std::int64_t stride, std::int64_t n_inner,
                    std::int64_t inner_stride, std::int64_t n_outer, std::int64_t outer_stride,
                    LineScratch& s) {
  std::int32_t* fp = s.f_pos.data();
  std::int32_t* fn = s.f_neg.data();
  const std::int32_t* dp = s.d_pos.data();
  const std::int32_t* dn = s.d_neg.data();
  for (std::int64_t o = 0; o < n_outer; ++o) {
    for (std::int64_t in = 0; in < n_inner; ++in) {
      float* line = data + o * outer_stride + in * inner_stride;
      bool has_free = false;
      bool has_occ = false;
      bool has_neg_site = false;
      for (int q = 0; q < n_axis; ++q) {
        const float x = line[q * stride];
        const bool fr = x > 0.0f;
        has_free = has_free || fr;
        has_occ = has_occ || !fr;
        has_neg_site = has_neg_site || x != -kInf;
        fp[q] = fr ? static_cast<std::int32_t>(x) : 0;
        fn[q] = fr ? 0 : (x == -kInf ? kNoSite : static_cast<std::int32_t>(-x));
      }
      if (has_occ && !has_neg_site) continue;  // all wall without free site: stays -kInf
      if (has_free) lower_envelope_1d(fp, s.d_pos.data(), s, n_axis);
      // The common case in the y and z passes (whose lines always start and end with a padding
      // wall voxel): only those two end voxels are occupied. Their nearest free voxel is then
      // the adjacent one, so the negative transform is skipped.
      bool inner_occ = false;
      for (int q = 1; q + 1 < n_axis && !inner_occ; ++q) inner_occ = fp[q] == 0;
      if (has_free && !inner_occ) {
        line[0] = -1.0f;
        line[(n_axis - 1) * stride] = -1.0f;
        for (int q = 1; q + 1 < n_axis; ++q) line[q * stride] = static_cast<float>(dp[q]);
        continue;
      }
      if (has_occ) lower_envelope_1d(fn, s.d_neg.data(), s, n_axis);
      for (int q = 0; q < n_axis; ++q) {
        float& x = line[q * stride];
        if (x > 0.0f) {
          x = static_cast<float>(dp[q]);
        } else {
          x = dn[q] == kNoSite ? -kInf : -static_cast<float>(dn[q]);
        }
      }
    }
  }
}

}  // namespace

// Storage: the field is kept on the grid padded by one layer of wall voxels on every side
// (padded index = index + 1). The padding holds the exact signed distance of those wall
// voxels, which makes the interpolant well defined up to the world box faces, where it is
// <= 0 (the faces lie half way between a free border voxel at +res and a wall voxel at <= -res).
Esdf::Esdf(const OccupancyGrid& grid) : grid_(grid) {
  const Eigen::Vector3i n = grid_.size();
  if (grid_.num_voxels() <= 0) return;
  psize_ = n.array() + 2;
  const int px = psize_.x();
  const int py = psize_.y();
  const int pz = psize_.z();
  const std::int64_t sy = px;
  const std::int64_t sz = static_cast<std::int64_t>(px) * py;
  const std::size_t total = static_cast<std::size_t>(sz) * static_cast<std::size_t>(pz);

  // Pass 1 (x): exact 1-D distances along each padded row. Rows of the padding shell are all
  // wall with no free site: -kInf.
  dist_m_.assign(total, -kInf);
  float* data = dist_m_.data();
  const std::uint8_t* occ = grid_.data();
  const int nx = n.x();
  for (int kp = 1; kp <= n.z(); ++kp) {
    for (int jp = 1; jp <= n.y(); ++jp) {
      const std::uint8_t* row = occ + static_cast<std::int64_t>(nx) * ((jp - 1) + static_cast<std::int64_t>(n.y()) * (kp - 1));
      float* out = data + kp * sz + jp * sy;  // out[ip], ip = 0..px-1; row[ip - 1] for 1..nx
      // Forward: distance to the previous occupied / free voxel (the left wall is occupied).
      int last_occ = 0;
      int last_free = -1;
      for (int ip = 1; ip <= nx; ++ip) {
        if (row[ip - 1] != 0) {
          last_occ = ip;
          out[ip] = last_free < 0 ? -kInf : -static_cast<float>((ip - last_free) * (ip - last_free));
        } else {
          last_free = ip;
          out[ip] = static_cast<float>((ip - last_occ) * (ip - last_occ));
        }
      }
      // Backward: the next occupied / free voxel (the right wall is occupied).
      int next_occ = px - 1;
      int next_free = -1;
      for (int ip = nx; ip >= 1; --ip) {
        if (row[ip - 1] != 0) {
          next_occ = ip;
          if (next_free >= 0) out[ip] = std::max(out[ip], -static_cast<float>((next_free - ip) * (next_free - ip)));
        } else {
          next_free = ip;
          out[ip] = std::min(out[ip], static_cast<float>((next_occ - ip) * (next_occ - ip)));
        }
      }
      // The two wall voxels of the row: distance to the first / last free voxel.
      if (next_free >= 0) {
        out[0] = -static_cast<float>(next_free * next_free);
        out[px - 1] = -static_cast<float>((px - 1 - last_free) * (px - 1 - last_free));
      }
    }
  }
  // Pass 2 (y) and pass 3 (z).
  LineScratch scratch(psize_.maxCoeff());
  transform_axis(data, py, sy, px, 1, pz, sz, scratch);
  transform_axis(data, pz, sz, px, 1, py, sy, scratch);

  // Squared voxels to signed metres. With no free voxel at all, occupied voxels get minus the
  // padded grid diagonal.
  const double res = grid_.resolution_m();
  const auto cap = static_cast<float>(
      std::sqrt(static_cast<double>(px) * px + static_cast<double>(py) * py + static_cast<double>(pz) * pz) * res);
  const auto res_f = static_cast<float>(res);
  for (std::size_t idx = 0; idx < total; ++idx) {
    const float x = data[idx];
    if (x > 0.0f) {
      data[idx] = std::sqrt(x) * res_f;
    } else if (x == -kInf) {
      data[idx] = -cap;
    } else {
      data[idx] = -std::sqrt(-x) * res_f;
    }
  }
}

double Esdf::voxel_distance(const Eigen::Vector3i& idx) const noexcept {
  if (dist_m_.empty()) return -std::numeric_limits<double>::infinity();
  const Eigen::Vector3i pidx = idx.array() + 1;
  if ((pidx.array() >= 0).all() && (pidx.array() < psize_.array()).all()) {
    return dist_m_[static_cast<std::size_t>(padded_linear(pidx))];
  }
  // Beyond the wall layer: whatever distance() says at that centre (negative).
  return distance(grid_.center_of(idx));
}

double Esdf::interpolate(const Eigen::Vector3d& p_m, Eigen::Vector3d* grad) const noexcept {
  // Continuous padded-voxel coordinate: padded voxel ip has its centre at u = ip.
  const double inv_res = 1.0 / grid_.resolution_m();
  int i0[3];
  double t[3];
  for (int a = 0; a < 3; ++a) {
    const double u = (p_m[a] - grid_.min_m()[a]) * inv_res + 0.5;
    int c = static_cast<int>(std::floor(u));
    c = std::clamp(c, 0, psize_[a] - 2);
    i0[a] = c;
    t[a] = u - c;
  }
  const std::int64_t sy = psize_.x();
  const std::int64_t sz = static_cast<std::int64_t>(psize_.x()) * psize_.y();
  const float* b = dist_m_.data() + i0[0] + sy * i0[1] + sz * i0[2];
  const double c000 = b[0];
  const double c100 = b[1];
  const double c010 = b[sy];
  const double c110 = b[sy + 1];
  const double c001 = b[sz];
  const double c101 = b[sz + 1];
  const double c011 = b[sz + sy];
  const double c111 = b[sz + sy + 1];
  const double tx = t[0];
  const double ty = t[1];
  const double tz = t[2];
  // Interpolate along x, then y, then z.
  const double c00 = c000 + tx * (c100 - c000);
  const double c10 = c010 + tx * (c110 - c010);
  const double c01 = c001 + tx * (c101 - c001);
  const double c11 = c011 + tx * (c111 - c011);
  const double c0 = c00 + ty * (c10 - c00);
  const double c1 = c01 + ty * (c11 - c01);
  const double value = c0 + tz * (c1 - c0);
  if (grad != nullptr) {
    const double dx0 = (c100 - c000) + ty * ((c110 - c010) - (c100 - c000));
    const double dx1 = (c101 - c001) + ty * ((c111 - c011) - (c101 - c001));
    const double dx = dx0 + tz * (dx1 - dx0);
    const double dy = (c10 - c00) + tz * ((c11 - c01) - (c10 - c00));
    const double dz = c1 - c0;
    *grad = Eigen::Vector3d(dx, dy, dz) * inv_res;
  }
  return value;
}

double Esdf::distance(const Eigen::Vector3d& p_m) const noexcept {
  return distance_and_gradient(p_m, nullptr);
}

double Esdf::error_bound_m() const noexcept { return std::sqrt(3.0) * grid_.resolution_m(); }

double Esdf::certify(const Eigen::Vector3d& p_m, double d, double needed_m) const noexcept {
  const double bound = error_bound_m();
  if (d - bound >= needed_m) return d;
  if (d < 0.0) return d;
  return std::min(d, grid_.occupied_distance(p_m, std::max(needed_m, 0.0) + bound));
}

double Esdf::distance_and_gradient(const Eigen::Vector3d& p_m,
                                   Eigen::Vector3d* grad) const noexcept {
  if (dist_m_.empty() || !p_m.allFinite()) {
    if (grad != nullptr) grad->setZero();
    return -std::numeric_limits<double>::infinity();
  }
  const Eigen::Vector3d lo = grid_.min_m();
  const Eigen::Vector3d hi = grid_.max_m();
  Eigen::Vector3d q = p_m;
  bool clamped[3] = {false, false, false};
  bool any = false;
  for (int a = 0; a < 3; ++a) {
    if (q[a] < lo[a]) {
      q[a] = lo[a];
      clamped[a] = any = true;
    } else if (q[a] > hi[a]) {
      q[a] = hi[a];
      clamped[a] = any = true;
    }
  }
  if (!any) return interpolate(p_m, grad);
  // Outside: value at the nearest point of the box (<= 0 there) minus the distance to it.
  Eigen::Vector3d gq;
  const double vq = interpolate(q, grad != nullptr ? &gq : nullptr);
  const Eigen::Vector3d r = p_m - q;
  const double out = r.norm();
  if (grad != nullptr) {
    for (int a = 0; a < 3; ++a) {
      if (clamped[a]) gq[a] = 0.0;
    }
    *grad = gq - r / out;
  }
  return vq - out;
}

}  // namespace apace

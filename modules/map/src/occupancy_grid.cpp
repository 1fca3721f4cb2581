#include "apace/map/occupancy_grid.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace apace {
namespace {

// Converts a continuous voxel coordinate to an int without undefined behaviour for huge
// values or NaN (NaN maps to the low clamp, i.e. out of bounds).
int safe_floor_to_int(double v) noexcept {
  constexpr double kLimit = 1.0e9;
  if (!(v >= -kLimit)) return -static_cast<int>(kLimit);
  if (v > kLimit) return static_cast<int>(kLimit);
  return static_cast<int>(std::floor(v));
}

}  // namespace

OccupancyGrid::OccupancyGrid(const Eigen::Vector3d& min_m, const Eigen::Vector3d& max_m,
                             double resolution_m)
    : min_m_(min_m), res_(resolution_m) {
  assert(resolution_m > 0.0 && std::isfinite(resolution_m));
  if (!(res_ > 0.0) || !std::isfinite(res_)) res_ = 0.1;  // defensive: keep the object usable
  for (int a = 0; a < 3; ++a) {
    const double extent = max_m[a] - min_m[a];
    // A small tolerance so that e.g. 1.1 / 0.1 = 11.000000000000002 gives 11 voxels, not 12.
    const double cells = std::ceil(extent / res_ - 1e-6);
    int n = 1;
    if (cells > 1.0) n = cells > 1.0e6 ? 1'000'000 : static_cast<int>(cells);
    size_[a] = n;
    // The world box is snapped to whole voxels: max = min + size * resolution.
    max_m_[a] = min_m_[a] + n * res_;
  }
  occ_.assign(static_cast<std::size_t>(size_.x()) * static_cast<std::size_t>(size_.y()) *
                  static_cast<std::size_t>(size_.z()),
              0);
}

bool OccupancyGrid::in_bounds(const Eigen::Vector3i& idx) const noexcept {
  return idx.x() >= 0 && idx.y() >= 0 && idx.z() >= 0 && idx.x() < size_.x() &&
         idx.y() < size_.y() && idx.z() < size_.z();
}

bool OccupancyGrid::inside_world(const Eigen::Vector3d& p_m) const noexcept {
  for (int a = 0; a < 3; ++a) {
    if (!(p_m[a] >= min_m_[a] && p_m[a] <= max_m_[a])) return false;  // NaN -> false
  }
  return true;
}

Eigen::Vector3i OccupancyGrid::index_of(const Eigen::Vector3d& p_m) const noexcept {
  Eigen::Vector3i idx;
  for (int a = 0; a < 3; ++a) idx[a] = safe_floor_to_int((p_m[a] - min_m_[a]) / res_);
  return idx;
}

Eigen::Vector3d OccupancyGrid::center_of(const Eigen::Vector3i& idx) const noexcept {
  return min_m_ + (idx.cast<double>().array() + 0.5).matrix() * res_;
}

bool OccupancyGrid::occupied(const Eigen::Vector3i& idx) const noexcept {
  if (!in_bounds(idx)) return true;
  return occ_[static_cast<std::size_t>(linear(idx))] != 0;
}

void OccupancyGrid::set_occupied(const Eigen::Vector3i& idx, bool occ) noexcept {
  if (!in_bounds(idx)) return;
  occ_[static_cast<std::size_t>(linear(idx))] = occ ? 1 : 0;
}

void OccupancyGrid::add_box(const Eigen::Vector3d& center_m, const Eigen::Vector3d& size_m,
                            double yaw_rad, double inflation_m) {
  if (occ_.empty()) return;
  const Eigen::Vector3d half = (size_m.cwiseAbs() * 0.5).array() + inflation_m;
  if (!(half.minCoeff() >= 0.0) || !center_m.allFinite() || !std::isfinite(yaw_rad)) return;
  const double c = std::cos(yaw_rad);
  const double s = std::sin(yaw_rad);
  // World-frame axis-aligned bounds of the rotated box, to limit the voxels tested.
  const double ex = std::abs(c) * half.x() + std::abs(s) * half.y();
  const double ey = std::abs(s) * half.x() + std::abs(c) * half.y();
  const Eigen::Vector3d ext(ex, ey, half.z());
  Eigen::Vector3i lo;
  Eigen::Vector3i hi;
  for (int a = 0; a < 3; ++a) {
    // Voxel centre min + (i + 0.5) res inside [center - ext, center + ext], with one voxel of
    // margin against rounding; the exact test below decides.
    const double u_lo = (center_m[a] - ext[a] - min_m_[a]) / res_ - 0.5;
    const double u_hi = (center_m[a] + ext[a] - min_m_[a]) / res_ - 0.5;
    lo[a] = std::max(0, safe_floor_to_int(u_lo));
    hi[a] = std::min(size_[a] - 1, safe_floor_to_int(u_hi) + 1);
    if (lo[a] > hi[a]) return;
  }
  for (int k = lo.z(); k <= hi.z(); ++k) {
    const double pz = min_m_.z() + (k + 0.5) * res_ - center_m.z();
    if (std::abs(pz) > half.z()) continue;
    for (int j = lo.y(); j <= hi.y(); ++j) {
      const double py = min_m_.y() + (j + 0.5) * res_ - center_m.y();
      std::int64_t lin = linear(Eigen::Vector3i(lo.x(), j, k));
      for (int i = lo.x(); i <= hi.x(); ++i, ++lin) {
        const double px = min_m_.x() + (i + 0.5) * res_ - center_m.x();
        // Rotate the offset into the box frame (rotation by -yaw).
        const double bx = c * px + s * py;
        const double by = -s * px + c * py;
        if (std::abs(bx) <= half.x() && std::abs(by) <= half.y()) {
          occ_[static_cast<std::size_t>(lin)] = 1;
        }
      }
    }
  }
}

namespace {

// Separating-axis test of an axis-aligned square [x0, x1] x [y0, y1] against a rectangle of
// half extents (hx, hy) at (cx, cy) rotated by yaw (cosine c, sine s); strict overlap.
bool square_overlaps_rect(double x0, double x1, double y0, double y1, double cx, double cy, double hx, double hy,
                          double c, double s) noexcept {
  constexpr double kTouch = 1e-9;
  const double ex = std::abs(c) * hx + std::abs(s) * hy, ey = std::abs(s) * hx + std::abs(c) * hy;
  if (x1 <= cx - ex + kTouch || x0 >= cx + ex - kTouch || y1 <= cy - ey + kTouch || y0 >= cy + ey - kTouch) return false;
  // The rectangle's own axes u = (c, s), v = (-s, c): project the square's centre and radius.
  const double qx = 0.5 * (x0 + x1) - cx, qy = 0.5 * (y0 + y1) - cy, r = 0.5 * (x1 - x0);
  const double ru = r * (std::abs(c) + std::abs(s));
  return std::abs(c * qx + s * qy) < hx + ru - kTouch && std::abs(-s * qx + c * qy) < hy + ru - kTouch;
}

}  // namespace

void OccupancyGrid::add_box_covering(const Eigen::Vector3d& center_m, const Eigen::Vector3d& size_m, double yaw_rad) {
  if (occ_.empty()) return;
  const Eigen::Vector3d half = size_m.cwiseAbs() * 0.5;
  if (!(half.minCoeff() >= 0.0) || !center_m.allFinite() || !std::isfinite(yaw_rad)) return;
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  const Eigen::Vector3d ext(std::abs(c) * half.x() + std::abs(s) * half.y(), std::abs(s) * half.x() + std::abs(c) * half.y(),
                            half.z());
  Eigen::Vector3i lo, hi;
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::max(0, safe_floor_to_int((center_m[a] - ext[a] - min_m_[a]) / res_) - 1);
    hi[a] = std::min(size_[a] - 1, safe_floor_to_int((center_m[a] + ext[a] - min_m_[a]) / res_) + 1);
    if (lo[a] > hi[a]) return;
  }
  for (int k = lo.z(); k <= hi.z(); ++k) {
    const double z0 = min_m_.z() + k * res_;
    if (z0 + res_ <= center_m.z() - half.z() + 1e-9 || z0 >= center_m.z() + half.z() - 1e-9) continue;
    for (int j = lo.y(); j <= hi.y(); ++j) {
      const double y0 = min_m_.y() + j * res_;
      std::int64_t lin = linear(Eigen::Vector3i(lo.x(), j, k));
      for (int i = lo.x(); i <= hi.x(); ++i, ++lin) {
        const double x0 = min_m_.x() + i * res_;
        if (square_overlaps_rect(x0, x0 + res_, y0, y0 + res_, center_m.x(), center_m.y(), half.x(), half.y(), c, s)) {
          occ_[static_cast<std::size_t>(lin)] = 1;
        }
      }
    }
  }
}

void OccupancyGrid::close_beyond(const Eigen::Vector3d& declared_max_m) {
  for (int a = 0; a < 3; ++a) {
    if (!(declared_max_m[a] < max_m_[a] - 1e-9)) continue;
    Eigen::Vector3d lo = min_m_, hi = max_m_;
    lo[a] = declared_max_m[a];
    add_box_covering(0.5 * (lo + hi), hi - lo, 0.0);
  }
}

double OccupancyGrid::occupied_distance(const Eigen::Vector3d& p, double radius_m) const noexcept {
  if (!p.allFinite() || !inside_world(p)) return 0.0;
  double best = std::min({radius_m, (p - min_m_).minCoeff(), (max_m_ - p).minCoeff()});
  if (occ_.empty()) return best;
  const Eigen::Vector3i lo = index_of(p - Eigen::Vector3d::Constant(best)).cwiseMax(0);
  const Eigen::Vector3i hi = index_of(p + Eigen::Vector3d::Constant(best)).cwiseMin(size_ - Eigen::Vector3i::Ones());
  double best_sq = best * best;
  for (int k = lo.z(); k <= hi.z(); ++k) {
    const double z0 = min_m_.z() + k * res_;
    const double dz = std::max({z0 - p.z(), 0.0, p.z() - z0 - res_});
    if (dz * dz >= best_sq) continue;
    for (int j = lo.y(); j <= hi.y(); ++j) {
      const double y0 = min_m_.y() + j * res_;
      const double dy = std::max({y0 - p.y(), 0.0, p.y() - y0 - res_});
      const double dyz = dy * dy + dz * dz;
      if (dyz >= best_sq) continue;
      std::int64_t lin = linear(Eigen::Vector3i(lo.x(), j, k));
      for (int i = lo.x(); i <= hi.x(); ++i, ++lin) {
        if (occ_[static_cast<std::size_t>(lin)] == 0) continue;
        const double x0 = min_m_.x() + i * res_;
        const double dx = std::max({x0 - p.x(), 0.0, p.x() - x0 - res_});
        best_sq = std::min(best_sq, dx * dx + dyz);
      }
    }
  }
  return std::sqrt(best_sq);
}

}  // namespace apace

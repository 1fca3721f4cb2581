#include "apace/guidance/trajectory_view.hpp"

#include <algorithm>
#include <cmath>

namespace apace::guidance {

bool well_formed(const TrajectoryView& v) noexcept {
  if (v.num_position_points < 4 || v.num_position_points > kMaxControlPoints) return false;
  if (v.num_yaw_points != 0 && v.num_yaw_points != v.num_position_points) return false;
  if (!(v.knot_span_s > 0.0) || !std::isfinite(v.knot_span_s)) return false;
  return v.position_m != nullptr && (v.num_yaw_points == 0 || v.yaw_rad != nullptr);
}

bool TrajectoryBuffer::assign(const TrajectoryView& v) noexcept {
  if (!well_formed(v)) return false;
  header_ = v;
  std::copy_n(v.position_m, 3 * v.num_position_points, position_m_.begin());
  std::copy_n(v.yaw_rad, v.num_yaw_points, yaw_rad_.begin());
  return true;
}

TrajectoryView TrajectoryBuffer::view() const noexcept {
  TrajectoryView v = header_;
  v.position_m = position_m_.data();
  v.yaw_rad = yaw_rad_.data();
  return v;
}

}  // namespace apace::guidance

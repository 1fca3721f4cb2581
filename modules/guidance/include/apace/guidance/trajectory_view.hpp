#pragma once
// The trajectory guidance follows: uniform cubic B-splines for position and yaw on the same
// knots (the convention of modules/bspline), t = 0 at start_time_ns, in the map frame (ENU).
// TrajectoryView reads arrays it does not own (a message, a buffer); TrajectoryBuffer is a
// fixed-capacity copy, for the code that must keep one without allocating.
#include <array>
#include <cstdint>

namespace apace::guidance {

// The capacity of a trajectory (the Trajectory_ message's MAX_CONTROL_POINTS; rt/ checks
// that they agree).
inline constexpr std::uint32_t kMaxControlPoints = 160;

struct TrajectoryView {
  std::uint32_t plan_id = 0;
  std::uint32_t goal_id = 0;
  std::uint64_t stamp_ns = 0;       // CLOCK_MONOTONIC when it was published (its age is judged by it)
  std::uint64_t start_time_ns = 0;  // CLOCK_MONOTONIC at t = 0
  double knot_span_s = 0.0;
  std::uint32_t num_position_points = 0;
  const double* position_m = nullptr;  // x0 y0 z0 x1 ... (3 * num_position_points)
  std::uint32_t num_yaw_points = 0;    // 0, or num_position_points
  const double* yaw_rad = nullptr;
};

// Counts within capacity, at least 4 position points, a positive finite knot span and
// non-null arrays for the counts given. The numbers themselves are the receiver's check.
bool well_formed(const TrajectoryView& v) noexcept;

class TrajectoryBuffer {
 public:
  // Copies v; false (and unchanged) when v is not well_formed.
  bool assign(const TrajectoryView& v) noexcept;
  // A view of the copy (empty before the first assign).
  TrajectoryView view() const noexcept;
  bool empty() const noexcept { return header_.num_position_points == 0; }

 private:
  TrajectoryView header_{};  // its pointers unused
  std::array<double, 3 * kMaxControlPoints> position_m_{};
  std::array<double, kMaxControlPoints> yaw_rad_{};
};

}  // namespace apace::guidance

#include "apace/rt/trajectory_message.hpp"

namespace apace::rt {

Status to_message(const Trajectory& traj, std::uint64_t start_time_ns, std::uint32_t plan_id, std::uint32_t goal_id,
                  msg::Trajectory& out) {
  const int n = traj.position.num_control_points();
  if (traj.position.empty()) return make_error(ErrorCode::kInvalidArgument, "trajectory has no position spline");
  if (n > static_cast<int>(msg::kMaxControlPoints))
    return make_error(ErrorCode::kCapacityExceeded, "trajectory has " + std::to_string(n) +
                                                        " control points, the message holds " +
                                                        std::to_string(msg::kMaxControlPoints));
  out.plan_id = plan_id;
  out.goal_id = goal_id;
  out.start_time_ns = start_time_ns;
  out.knot_span_s = traj.position.dt();
  out.num_position_points = static_cast<std::uint32_t>(n);
  const auto& q = traj.position.control_points();
  for (int i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) out.position_m[3 * i + d] = q(d, i);
  if (traj.yaw.num_control_points() == n) {
    out.num_yaw_points = static_cast<std::uint32_t>(n);
    for (int i = 0; i < n; ++i) out.yaw_rad[i] = traj.yaw.control_points()(0, i);
  } else {
    out.num_yaw_points = 0;
  }
  return {};
}

void hold_trajectory(const double position_m[3], double yaw_rad, std::uint64_t start_time_ns, std::uint32_t plan_id,
                     std::uint32_t goal_id, msg::Trajectory& out) noexcept {
  out.plan_id = plan_id;
  out.goal_id = goal_id;
  out.start_time_ns = start_time_ns;
  out.knot_span_s = 0.5;
  out.num_position_points = 4;
  out.num_yaw_points = 4;
  for (int i = 0; i < 4; ++i) {
    for (int d = 0; d < 3; ++d) out.position_m[3 * i + d] = position_m[d];
    out.yaw_rad[i] = yaw_rad;
  }
}

}  // namespace apace::rt

#include "apace/rt/guidance_messages.hpp"

namespace apace::rt {

namespace {
using guidance::SetpointMode;
constexpr bool same(SetpointMode a, msg::SetpointMode b) { return static_cast<int>(a) == static_cast<int>(b); }
static_assert(same(SetpointMode::kTracking, msg::SetpointMode::kTracking) &&
                  same(SetpointMode::kHolding, msg::SetpointMode::kHolding) &&
                  same(SetpointMode::kIdle, msg::SetpointMode::kIdle) &&
                  same(SetpointMode::kRejoining, msg::SetpointMode::kRejoining),
              "guidance and Setpoint_ modes differ");
}  // namespace

guidance::TrajectoryView view_of(const msg::Trajectory& m) noexcept {
  guidance::TrajectoryView v;
  v.plan_id = m.plan_id;
  v.goal_id = m.goal_id;
  v.stamp_ns = m.header.stamp_ns;
  v.start_time_ns = m.start_time_ns;
  v.knot_span_s = m.knot_span_s;
  v.num_position_points = m.num_position_points;
  v.position_m = m.position_m;
  v.num_yaw_points = m.num_yaw_points;
  v.yaw_rad = m.yaw_rad;
  return v;
}

guidance::VehicleState vehicle_state_of(const msg::Odometry& o) noexcept {
  guidance::VehicleState s;
  s.stamp_ns = o.header.stamp_ns;
  for (int d = 0; d < 3; ++d) s.position_m[d] = o.position_m[d], s.velocity_mps[d] = o.velocity_mps[d];
  s.yaw_rad = yaw_rad(o);
  return s;
}

void to_message(const guidance::Setpoint& s, std::uint64_t seq, std::uint64_t now_ns, msg::Setpoint& out) noexcept {
  stamp(out.header, msg::kFrameMapEnu, seq, now_ns);
  out.plan_id = s.plan_id;
  out.mode = static_cast<std::uint8_t>(s.mode);
  for (int d = 0; d < 3; ++d) {
    out.position_m[d] = s.position_m[d];
    out.velocity_mps[d] = s.velocity_mps[d];
    out.acceleration_mps2[d] = s.acceleration_mps2[d];
  }
  out.yaw_rad = s.yaw_rad;
  out.yaw_rate_radps = s.yaw_rate_radps;
}

guidance::GoalCommandInput command_input(std::uint8_t goal_command) noexcept {
  switch (static_cast<msg::GoalCommand>(goal_command)) {
    case msg::GoalCommand::kFlyTo: return guidance::GoalCommandInput::kFlyTo;
    case msg::GoalCommand::kHold: return guidance::GoalCommandInput::kHold;
    case msg::GoalCommand::kLand: return guidance::GoalCommandInput::kLand;
  }
  return guidance::GoalCommandInput::kNone;
}

}  // namespace apace::rt

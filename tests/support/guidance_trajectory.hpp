#pragma once
// Test trajectories for modules/guidance: a planner Trajectory as a receiver sees it (the
// arrays of a Trajectory_ message, through rt's view_of), in owned, editable storage.
#include <cstdint>
#include <vector>

#include "apace/guidance/trajectory_view.hpp"
#include "apace/planner/trajectory.hpp"

namespace apace::guidance::test {

struct TestTrajectory {
  TrajectoryView meta;  // counts and times; its pointers unused
  std::vector<double> position_m;
  std::vector<double> yaw_rad;
  operator TrajectoryView() const {  // NOLINT(google-explicit-constructor): a view of it
    TrajectoryView v = meta;
    v.position_m = position_m.data();
    v.yaw_rad = yaw_rad.data();
    return v;
  }
};

// The position and (when its control points match) yaw splines, published at stamp_ns.
inline TestTrajectory trajectory_of(const Trajectory& tr, std::uint64_t start_ns, std::uint64_t stamp_ns,
                                    std::uint32_t plan_id) {
  TestTrajectory t;
  const int n = tr.position.num_control_points();
  t.meta.plan_id = plan_id;
  t.meta.goal_id = 1;
  t.meta.stamp_ns = stamp_ns;
  t.meta.start_time_ns = start_ns;
  t.meta.knot_span_s = tr.position.dt();
  t.meta.num_position_points = static_cast<std::uint32_t>(n);
  for (int i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) t.position_m.push_back(tr.position.control_points()(d, i));
  if (tr.yaw.num_control_points() == n) {
    t.meta.num_yaw_points = static_cast<std::uint32_t>(n);
    for (int i = 0; i < n; ++i) t.yaw_rad.push_back(tr.yaw.control_points()(0, i));
  }
  return t;
}

// Standing at position_m with yaw_rad: 4 equal control points, 0.5 s apart.
inline TestTrajectory standing_trajectory(const double position_m[3], double yaw_rad, std::uint64_t start_ns,
                                          std::uint64_t stamp_ns, std::uint32_t plan_id) {
  TestTrajectory t;
  t.meta.plan_id = plan_id;
  t.meta.goal_id = 1;
  t.meta.stamp_ns = stamp_ns;
  t.meta.start_time_ns = start_ns;
  t.meta.knot_span_s = 0.5;
  t.meta.num_position_points = t.meta.num_yaw_points = 4;
  for (int i = 0; i < 4; ++i) {
    for (int d = 0; d < 3; ++d) t.position_m.push_back(position_m[d]);
    t.yaw_rad.push_back(yaw_rad);
  }
  return t;
}

}  // namespace apace::guidance::test

#include "apace/planner/planning_world.hpp"
#include "apace/planner/planner.hpp"

#include <cmath>

#include "apace/scenario/scenario.hpp"

namespace apace {

Result<PlanningWorld> build_world(const Scenario& s) {
  OccupancyGrid grid(s.world_min_m, s.world_max_m, s.resolution_m);
  for (const BoxObstacle& box : s.obstacles) grid.add_box_covering(box.center_m, box.size_m, box.yaw_rad);
  grid.close_beyond(s.world_max_m);
  PlanningWorld world;
  world.esdf = Esdf(grid);
  world.features_m = s.features;
  world.limits = {s.v_max_mps, s.a_max_mps2, s.yaw_rate_max_radps};
  world.camera = {s.camera.hfov_deg * M_PI / 180.0, s.camera.vfov_deg * M_PI / 180.0, s.camera.depth_m,
                  s.camera.rate_hz};
  return world;
}

PlanRequest scenario_request(const Scenario& s) {
  PlanRequest r;
  r.start.position_m = s.start_position_m;
  r.start.velocity_mps = s.start_velocity_mps;
  r.start.acceleration_mps2 = s.start_acceleration_mps2;
  r.start_yaw_rad = s.start_yaw_rad;
  r.goal_m = s.goal_position_m;
  return r;
}

}  // namespace apace

#include <algorithm>
#include <cmath>

#include "families.hpp"

namespace apace::worlds_detail {

void set_room(Scenario& s, double length_m, double width_m, double height_m, Texture walls) {
  s.world_min_m = Eigen::Vector3d(0.0, -0.5 * width_m, 0.0);
  s.world_max_m = Eigen::Vector3d(length_m, 0.5 * width_m, height_m);
  s.walls_texture = walls;
}

void add_box(Scenario& s, const std::string& name, const Eigen::Vector3d& center_m, const Eigen::Vector3d& size_m,
             double yaw_rad, Texture texture) {
  BoxObstacle b;
  b.name = name;
  b.center_m = center_m;
  b.size_m = size_m;
  b.yaw_rad = yaw_rad;
  b.texture = texture;
  s.obstacles.push_back(std::move(b));
}

void add_floor_box(Scenario& s, const std::string& name, double x, double y, double sx, double sy, double height_m,
                   double yaw_rad, Texture texture) {
  add_box(s, name, Eigen::Vector3d(x, y, 0.5 * height_m), Eigen::Vector3d(sx, sy, height_m), yaw_rad, texture);
}

Texture rich_or_none(Rng& rng, double rich_share) { return rng.uniform01() < rich_share ? Texture::kRich : Texture::kNone; }

void set_end_to_end(Rng& rng, Scenario& s) {
  const double w = s.world_max_m.y() - s.world_min_m.y();
  const double h = s.world_max_m.z();
  const double z_hi = std::max(1.0, std::min(2.0, h - 1.0));
  // One draw per statement: the order of evaluation of function arguments is unspecified, and
  // would make the same seed give other worlds on another compiler or architecture.
  const double y0 = rng.uniform(-0.25 * w, 0.25 * w), z0 = rng.uniform(1.0, z_hi);
  const double y1 = rng.uniform(-0.25 * w, 0.25 * w), z1 = rng.uniform(1.0, z_hi);
  s.start_position_m = Eigen::Vector3d(s.world_min_m.x() + 1.5, y0, z0);
  s.goal_position_m = Eigen::Vector3d(s.world_max_m.x() - 1.5, y1, z1);
}

void draw_family(WorldFamily family, Rng& rng, const WorldGenConfig& config, Scenario& s) {
  switch (family) {
    case WorldFamily::kPillarForest: return draw_pillar_forest(rng, s);
    case WorldFamily::kSlalom: return draw_slalom(rng, s);
    case WorldFamily::kRoomsDoors: return draw_rooms_doors(rng, s);
    case WorldFamily::kWarehouse: return draw_warehouse(rng, s);
    case WorldFamily::kTexturedHall: return draw_textured_hall(rng, config, s);
    case WorldFamily::kTexturelessPanels: return draw_textureless_panels(rng, s);
    case WorldFamily::kBoxPiles: return draw_box_piles(rng, s);
  }
}

}  // namespace apace::worlds_detail

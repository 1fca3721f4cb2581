// Families built of walls and rows: rooms joined by doors, warehouse aisles.
#include <algorithm>
#include <cmath>
#include <vector>

#include "families.hpp"

namespace apace::worlds_detail {
namespace {

constexpr double kWallThickM = 0.2;

// A wall across the room at x, from floor to ceiling, with one door (a gap of door_w around
// door_y, door_h high): up to three boxes, poking 0.1 m into the room's walls.
void add_door_wall(Scenario& s, const std::string& name, double x, double door_y, double door_w, double door_h,
                   Texture texture) {
  const double y0 = s.world_min_m.y() - 0.1, y1 = s.world_max_m.y() + 0.1, h = s.world_max_m.z() + 0.1;
  const double lo = door_y - 0.5 * door_w, hi = door_y + 0.5 * door_w;
  add_box(s, name + "_a", Eigen::Vector3d(x, 0.5 * (y0 + lo), 0.5 * h), Eigen::Vector3d(kWallThickM, lo - y0, h), 0.0,
          texture);
  add_box(s, name + "_b", Eigen::Vector3d(x, 0.5 * (hi + y1), 0.5 * h), Eigen::Vector3d(kWallThickM, y1 - hi, h), 0.0,
          texture);
  add_box(s, name + "_lintel", Eigen::Vector3d(x, door_y, 0.5 * (door_h + h)),
          Eigen::Vector3d(kWallThickM, door_w + 0.02, h - door_h), 0.0, texture);
}

}  // namespace

void draw_rooms_doors(Rng& rng, Scenario& s) {
  const int rooms = 2 + static_cast<int>(rng.below(3));
  std::vector<double> room_len(static_cast<size_t>(rooms));
  double length = 0.0;
  for (double& l : room_len) length += (l = rng.uniform(5.0, 8.0));
  const double width = rng.uniform(6.0, 10.0), height = rng.uniform(3.0, 4.0);
  set_room(s, length, width, height, Texture::kNone);
  const Texture wall_texture = rich_or_none(rng, 0.6);
  double x = 0.0;
  std::vector<double> door_x;
  for (int r = 0; r + 1 < rooms; ++r) {
    x += room_len[static_cast<size_t>(r)];
    const double door_w = rng.uniform(1.2, 2.0), door_h = rng.uniform(2.0, std::min(2.6, height - 0.3));
    const double door_y = rng.uniform(-0.5 * width + 0.5 * door_w + 0.5, 0.5 * width - 0.5 * door_w - 0.5);
    add_door_wall(s, "wall_" + std::to_string(r), x, door_y, door_w, door_h, wall_texture);
    door_x.push_back(x);
  }
  // Furniture, kept 1.5 m off the walls with doors.
  x = 0.0;
  for (int r = 0; r < rooms; ++r) {
    const double len = room_len[static_cast<size_t>(r)];
    const int items = static_cast<int>(rng.below(4));
    for (int i = 0; i < items; ++i) {
      const double sx = rng.uniform(0.5, 1.5), sy = rng.uniform(0.5, 1.5);
      const double bx = x + rng.uniform(1.5, len - 1.5), by = rng.uniform(-0.5 * width + 0.5, 0.5 * width - 0.5);
      const double h = rng.uniform(0.5, 2.0), yaw = rng.uniform(0.0, M_PI);
      const Texture texture = rich_or_none(rng, 0.8);
      add_floor_box(s, "room" + std::to_string(r) + "_box_" + std::to_string(i), bx, by, sx, sy, h, yaw, texture);
    }
    x += len;
  }
  set_end_to_end(rng, s);
}

// Rows of shelving along x with cross-aisle gaps; start and goal in different aisles.
void draw_warehouse(Rng& rng, Scenario& s) {
  const double length = rng.uniform(20.0, 30.0), width = rng.uniform(12.0, 18.0), height = rng.uniform(4.0, 6.0);
  set_room(s, length, width, height, Texture::kNone);
  const double depth = rng.uniform(0.8, 1.2), aisle = rng.uniform(1.8, 3.0);
  const int rows = std::max(2, static_cast<int>((width - aisle) / (depth + aisle)));
  const double pitch = depth + aisle;
  const double y_first = -0.5 * (rows - 1) * pitch;
  for (int r = 0; r < rows; ++r) {
    const double y = y_first + r * pitch;
    double x = 4.0;
    int seg = 0;
    while (x < length - 4.0) {
      const double len = std::min(rng.uniform(4.0, 8.0), length - 4.0 - x);
      if (len > 1.0) {
        const double h = rng.uniform(2.5, height - 0.5);
        const Texture texture = rich_or_none(rng, 0.8);
        add_floor_box(s, "shelf_" + std::to_string(r) + "_" + std::to_string(seg++), x + 0.5 * len, y, len, depth, h,
                      0.0, texture);
      }
      x += len + rng.uniform(1.5, 2.5);
    }
  }
  // Aisle centres lie between rows (and outside the outer rows).
  const int aisles = rows + 1;
  const auto aisle_y = [&](int a) { return y_first - 0.5 * pitch + a * pitch; };
  const int a0 = static_cast<int>(rng.below(static_cast<std::uint64_t>(aisles)));
  int a1 = static_cast<int>(rng.below(static_cast<std::uint64_t>(aisles - 1)));
  if (a1 >= a0) ++a1;
  const double z_hi = std::min(2.5, height - 1.0);
  const double x0 = rng.uniform(5.0, 0.5 * length), z0 = rng.uniform(1.0, z_hi);
  const double x1 = rng.uniform(0.5 * length, length - 5.0), z1 = rng.uniform(1.0, z_hi);
  s.start_position_m = Eigen::Vector3d(x0, aisle_y(a0), z0);
  s.goal_position_m = Eigen::Vector3d(x1, aisle_y(a1), z1);
}

}  // namespace apace::worlds_detail

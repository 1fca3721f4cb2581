// Families in one open hall: pillar forest, slalom, textured hall, textureless room with
// panels, box piles.
#include <algorithm>
#include <cmath>

#include "families.hpp"

namespace apace::worlds_detail {

void draw_pillar_forest(Rng& rng, Scenario& s) {
  const double length = rng.uniform(16.0, 26.0), width = rng.uniform(8.0, 14.0), height = rng.uniform(3.5, 5.0);
  set_room(s, length, width, height, Texture::kNone);
  const double per_m2 = rng.uniform(0.06, 0.14);
  const int count = std::max(4, static_cast<int>(std::lround(per_m2 * (length - 6.0) * width)));
  for (int i = 0; i < count; ++i) {
    const double side = rng.uniform(0.3, 0.8);
    const double x = rng.uniform(3.0, length - 3.0), y = rng.uniform(-0.5 * width + 0.5, 0.5 * width - 0.5);
    const double yaw = rng.uniform(0.0, M_PI_2);
    const Texture texture = rich_or_none(rng, 0.7);
    add_floor_box(s, "pillar_" + std::to_string(i), x, y, side, side, height + 0.2, yaw, texture);
  }
  set_end_to_end(rng, s);
}

// Pillars on the start-goal line, alternately a little to either side, so the way weaves.
void draw_slalom(Rng& rng, Scenario& s) {
  const double length = rng.uniform(18.0, 26.0), width = rng.uniform(8.0, 12.0), height = rng.uniform(3.5, 4.5);
  set_room(s, length, width, height, rich_or_none(rng, 0.5));
  set_end_to_end(rng, s);
  s.goal_position_m.y() = s.start_position_m.y();
  const int count = 4 + static_cast<int>(rng.below(5));
  const double x0 = 4.0, x1 = length - 4.0;
  for (int i = 0; i < count; ++i) {
    const double side = rng.uniform(0.5, 0.8);
    const double x = x0 + (x1 - x0) * (i + 0.5) / count;
    const double offset = (i % 2 == 0 ? 1.0 : -1.0) * rng.uniform(0.0, 0.5);
    add_floor_box(s, "gate_" + std::to_string(i), x, s.start_position_m.y() + offset, side, side, height + 0.2, 0.0,
                  Texture::kRich);
  }
}

void scatter_boxes(Rng& rng, Scenario& s, int count, double min_m, double max_m, double rich_share) {
  const Eigen::Vector3d lo = s.world_min_m, hi = s.world_max_m;
  for (int i = 0; i < count; ++i) {
    const double sx = rng.uniform(min_m, max_m), sy = rng.uniform(min_m, max_m);
    const double h = rng.uniform(0.5, std::min(3.0, hi.z()));
    const double x = rng.uniform(lo.x() + 3.5, hi.x() - 3.5), y = rng.uniform(lo.y() + 0.5, hi.y() - 0.5);
    const double yaw = rng.uniform(0.0, M_PI);
    const Texture texture = rich_or_none(rng, rich_share);
    add_floor_box(s, "box_" + std::to_string(i), x, y, sx, sy, h, yaw, texture);
  }
}

// The feature-rich stress case: every wall, the floor and the ceiling textured, densely.
void draw_textured_hall(Rng& rng, const WorldGenConfig& config, Scenario& s) {
  const double length = rng.uniform(18.0, 26.0), width = rng.uniform(8.0, 12.0), height = rng.uniform(3.5, 5.0);
  set_room(s, length, width, height, Texture::kRich);
  const double lo = std::max(config.density_min_per_m2, 0.5 * config.density_max_per_m2);
  s.feature_density_per_m2 = rng.uniform(lo, config.density_max_per_m2);
  scatter_boxes(rng, s, 3 + static_cast<int>(rng.below(6)), 0.5, 2.0, 0.5);
  set_end_to_end(rng, s);
}

// Bare walls and untextured boxes; the only features are on four small rich panels hung on
// the walls (thin boxes touching the wall).
void draw_textureless_panels(Rng& rng, Scenario& s) {
  const double length = rng.uniform(16.0, 24.0), width = rng.uniform(8.0, 12.0), height = rng.uniform(3.5, 4.5);
  set_room(s, length, width, height, Texture::kNone);
  scatter_boxes(rng, s, 2 + static_cast<int>(rng.below(4)), 0.6, 1.8, 0.0);
  constexpr double kThick = 0.05;
  for (int i = 0; i < 4; ++i) {
    const double pw = rng.uniform(0.6, 1.0), ph = rng.uniform(0.6, 1.0), z = rng.uniform(1.0, std::min(2.5, height - 0.8));
    const std::string name = "panel_" + std::to_string(i);
    if (i < 3) {  // side walls, alternately
      const double y = (i % 2 == 0 ? 1.0 : -1.0) * (0.5 * width - 0.5 * kThick);
      add_box(s, name, Eigen::Vector3d(rng.uniform(3.0, length - 3.0), y, z), Eigen::Vector3d(pw, kThick, ph), 0.0,
              Texture::kRich);
    } else {  // the end wall behind the goal
      add_box(s, name, Eigen::Vector3d(length - 0.5 * kThick, rng.uniform(-0.3 * width, 0.3 * width), z),
              Eigen::Vector3d(kThick, pw, ph), 0.0, Texture::kRich);
    }
  }
  set_end_to_end(rng, s);
}

// Like the paper room: one or two piles of rich boxes across the way, a grid-textured box
// beside it and a few small rich boxes.
void draw_box_piles(Rng& rng, Scenario& s) {
  const double length = rng.uniform(18.0, 26.0), width = rng.uniform(10.0, 14.0), height = rng.uniform(3.5, 4.5);
  set_room(s, length, width, height, Texture::kNone);
  set_end_to_end(rng, s);
  const Eigen::Vector3d a = s.start_position_m, b = s.goal_position_m;
  const int piles = 1 + static_cast<int>(rng.below(2));
  for (int p = 0; p < piles; ++p) {
    const Eigen::Vector3d c = a + (b - a) * rng.uniform(0.3, 0.7);
    const int boxes = 3 + static_cast<int>(rng.below(3));
    for (int i = 0; i < boxes; ++i) {
      const double dx = rng.uniform(-1.0, 1.0), dy = rng.uniform(-1.0, 1.0);
      const double sx = rng.uniform(0.8, 1.6), sy = rng.uniform(0.8, 1.6);
      const double h = rng.uniform(0.8, std::min(3.3, height - 0.5)), yaw = rng.uniform(0.0, 0.6);
      add_floor_box(s, "pile" + std::to_string(p) + "_" + std::to_string(i), c.x() + dx, c.y() + dy, sx, sy, h, yaw,
                    Texture::kRich);
    }
  }
  const Eigen::Vector3d g = a + (b - a) * rng.uniform(0.15, 0.3);
  const double side = rng.uniform01() < 0.5 ? -1.0 : 1.0;
  const double offset = side * rng.uniform(1.0, 1.8);
  add_floor_box(s, "grid_box", g.x(), g.y() + offset, 1.2, 1.2, 1.8, 0.0, Texture::kGrid);
  const int small = 1 + static_cast<int>(rng.below(3));
  for (int i = 0; i < small; ++i) {
    const Eigen::Vector3d q = a + (b - a) * rng.uniform(0.6, 0.9);
    add_floor_box(s, "small_" + std::to_string(i), q.x(), q.y() + rng.uniform(-2.5, 2.5), 0.6, 0.6, 0.6, 0.0,
                  Texture::kRich);
  }
}

}  // namespace apace::worlds_detail

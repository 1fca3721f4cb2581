#pragma once
// Private to modules/worlds: each family draws its room, obstacles, start and goal positions
// into a Scenario; the generator adds limits, features, the start's motion and the checks.
#include <string>

#include "apace/core/rng.hpp"
#include "apace/scenario/scenario.hpp"
#include "apace/worlds/world_generator.hpp"

namespace apace::worlds_detail {

// The family's draw. density_per_m2 is the generator's draw; a family may replace it
// (the textured hall is dense by design).
void draw_family(WorldFamily family, Rng& rng, const WorldGenConfig& config, Scenario& s);

void draw_pillar_forest(Rng& rng, Scenario& s);
void draw_slalom(Rng& rng, Scenario& s);
void draw_rooms_doors(Rng& rng, Scenario& s);
void draw_warehouse(Rng& rng, Scenario& s);
void draw_textured_hall(Rng& rng, const WorldGenConfig& config, Scenario& s);
void draw_textureless_panels(Rng& rng, Scenario& s);
void draw_box_piles(Rng& rng, Scenario& s);

// Shared pieces.
void set_room(Scenario& s, double length_m, double width_m, double height_m, Texture walls);
void add_box(Scenario& s, const std::string& name, const Eigen::Vector3d& center_m, const Eigen::Vector3d& size_m,
             double yaw_rad, Texture texture);
// A box standing on the floor at (x, y), of the given footprint and height.
void add_floor_box(Scenario& s, const std::string& name, double x, double y, double sx, double sy, double height_m,
                   double yaw_rad, Texture texture);
Texture rich_or_none(Rng& rng, double rich_share);
// Start near x = min + 1.5 m and goal near x = max - 1.5 m, within the middle half of the
// width, at a flight height in [1, min(2, height - 1)].
void set_end_to_end(Rng& rng, Scenario& s);

}  // namespace apace::worlds_detail

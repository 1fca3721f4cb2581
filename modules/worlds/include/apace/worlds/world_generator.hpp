#pragma once
// Seeded generated worlds for measuring the planners beyond the paper room: pillar forests,
// slaloms, rooms joined by doors, warehouse aisles, halls with textured walls, textureless
// rooms with small rich panels, and box piles. Each world is a version-1 Scenario (write it
// with format_scenario_yaml), with a speed limit in [2, 6] m/s, a feature density in
// [5, 80] /m^2 and, for some, a start in mid-flight. Every world is solvable at the
// validation clearance: A* finds a path whose exact clearance holds, or the world is drawn
// again. The same family, seed and config give the same world, bit for bit.
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "apace/core/error.hpp"
#include "apace/scenario/scenario.hpp"

namespace apace {

enum class WorldFamily {
  kPillarForest,
  kSlalom,
  kRoomsDoors,
  kWarehouse,
  kTexturedHall,
  kTexturelessPanels,
  kBoxPiles,
};

// "pillar_forest", "slalom", "rooms_doors", "warehouse", "textured_hall",
// "textureless_panels", "box_piles".
std::string_view family_name(WorldFamily family);
Result<WorldFamily> parse_family(std::string_view name);
std::span<const WorldFamily> all_families();

struct WorldGenConfig {
  double clearance_m = 0.3;          // the validation clearance the world must be solvable at
  double endpoint_margin_m = 0.2;    // start and goal keep clearance_m + this from obstacles
  double v_min_mps = 2.0, v_max_mps = 6.0;
  double density_min_per_m2 = 5.0, density_max_per_m2 = 80.0;
  double mid_flight_share = 0.5;     // worlds whose start moves (velocity and acceleration != 0)
  double resolution_m = 0.1;
  int max_attempts = 40;             // draws before the generator gives up (kUnreachable)
};

struct GeneratedWorld {
  Scenario scenario;
  WorldFamily family = WorldFamily::kPillarForest;
  std::uint64_t seed = 0;
  int attempts = 0;                  // draws it took (1 = the first was solvable)
  double path_length_m = 0.0;        // A*'s path at the solvability check
};

// Draws the world of `family` for `seed` (errors: kInvalidArgument for a bad config,
// kUnreachable when no solvable draw was found within max_attempts).
Result<GeneratedWorld> generate_world(WorldFamily family, std::uint64_t seed, const WorldGenConfig& config = {});

// The file name the suite and apace-worlds give a world: "<family>_<seed>.yaml".
std::string world_file_name(WorldFamily family, std::uint64_t seed);

}  // namespace apace

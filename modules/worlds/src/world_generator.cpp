#include "apace/worlds/world_generator.hpp"

#include <array>
#include <cmath>

#include "apace/frontend/astar.hpp"
#include "apace/frontend/initial_trajectory.hpp"
#include "apace/map/esdf.hpp"
#include "apace/planner/planning_world.hpp"
#include "apace/scenario/exact_geometry.hpp"
#include "families.hpp"

namespace apace {
namespace {

constexpr std::array kFamilies{WorldFamily::kPillarForest,      WorldFamily::kSlalom,   WorldFamily::kRoomsDoors,
                               WorldFamily::kWarehouse,         WorldFamily::kTexturedHall,
                               WorldFamily::kTexturelessPanels, WorldFamily::kBoxPiles};
constexpr std::array<std::string_view, 7> kNames{"pillar_forest", "slalom",  "rooms_doors", "warehouse",
                                                 "textured_hall", "textureless_panels", "box_piles"};

// Exact clearance along a segment, sampled every 2 cm.
double segment_clearance(const ExactGeometry& g, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 0.02)));
  double d = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= n; ++i) d = std::min(d, g.distance(a + (b - a) * (static_cast<double>(i) / n)));
  return d;
}

Status check_config(const WorldGenConfig& c) {
  const bool ok = c.clearance_m >= 0.0 && c.endpoint_margin_m >= 0.0 && c.v_min_mps > 0.0 && c.v_max_mps >= c.v_min_mps &&
                  c.v_max_mps <= 20.0 && c.density_min_per_m2 >= 0.0 && c.density_max_per_m2 >= c.density_min_per_m2 &&
                  c.density_max_per_m2 <= 1000.0 && c.mid_flight_share >= 0.0 && c.mid_flight_share <= 1.0 &&
                  c.resolution_m >= 0.02 && c.resolution_m <= 1.0 && c.max_attempts >= 1;
  if (!ok) return make_error(ErrorCode::kInvalidArgument, "world generator: a config value is out of range");
  return {};
}

// The A* path at the clearance plus one voxel (a voxel-centre path then keeps the exact
// clearance too), shortcut; empty when there is none or it fails the exact check.
std::vector<Eigen::Vector3d> solvable_path(const Scenario& s, const ExactGeometry& exact, const WorldGenConfig& c) {
  // The planners' own map of the world (build_world), so the check sees what they will see.
  const auto world = build_world(s);
  if (!world) return {};
  const Esdf& esdf = world->esdf;
  AStarSearch astar;
  const double clearance = c.clearance_m + s.resolution_m;
  astar.configure(esdf, AStarConfig{clearance, 4'000'000, true, 1.0});
  std::vector<Eigen::Vector3d> path;
  if (!astar.search(s.start_position_m, s.goal_position_m, &path)) return {};
  path = shortcut_path(path, esdf, clearance);
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    if (segment_clearance(exact, path[i], path[i + 1]) < c.clearance_m) return {};
  }
  return path;
}

// A start in mid-flight moves along the path's first leg, slow enough to brake within the
// free stretch ahead, with a small acceleration.
void draw_start_motion(Rng& rng, const WorldGenConfig& c, const ExactGeometry& exact,
                       const std::vector<Eigen::Vector3d>& path, Scenario& s) {
  const Eigen::Vector3d leg = path[1] - path[0];
  const Eigen::Vector3d dir = leg.normalized();
  s.start_yaw_rad = rng.uniform(-M_PI, M_PI);
  if (rng.uniform01() >= c.mid_flight_share || leg.norm() < 1e-6) return;
  double speed = rng.uniform(0.3, 0.7) * s.v_max_mps;
  for (int k = 0; k < 4; ++k, speed *= 0.5) {
    const double stop_m = speed * speed / (2.0 * s.a_max_mps2);
    const Eigen::Vector3d ahead = s.start_position_m + dir * (1.5 * stop_m + 0.5);
    if (segment_clearance(exact, s.start_position_m, ahead) >= c.clearance_m + 0.1) {
      s.start_velocity_mps = dir * speed;
      const double ax = rng.uniform(-1.0, 1.0), ay = rng.uniform(-1.0, 1.0), az = rng.uniform(-0.3, 0.3);
      const Eigen::Vector3d a(ax, ay, az);
      s.start_acceleration_mps2 = a * (0.2 * s.a_max_mps2 / std::max(1.0, a.norm()));
      s.start_yaw_rad = std::atan2(dir.y(), dir.x()) + rng.uniform(-0.5, 0.5);
      return;
    }
  }
}

Scenario draw_common(WorldFamily family, std::uint64_t seed, Rng& rng, const WorldGenConfig& c) {
  Scenario s;
  s.name = world_file_name(family, seed);
  s.name.resize(s.name.size() - 5);  // without ".yaml"
  s.source_path = s.name;
  s.resolution_m = c.resolution_m;
  s.v_max_mps = rng.uniform(c.v_min_mps, c.v_max_mps);
  s.a_max_mps2 = rng.uniform(2.0, 3.5);
  s.yaw_rate_max_radps = 1.57;
  s.feature_density_per_m2 = rng.uniform(c.density_min_per_m2, c.density_max_per_m2);
  s.feature_seed = rng.next_u64() >> 1;
  worlds_detail::draw_family(family, rng, c, s);
  return s;
}

}  // namespace

std::string_view family_name(WorldFamily family) { return kNames[static_cast<size_t>(family)]; }

Result<WorldFamily> parse_family(std::string_view name) {
  for (std::size_t i = 0; i < kNames.size(); ++i) {
    if (kNames[i] == name) return kFamilies[i];
  }
  std::string known;
  for (const auto n : kNames) known += (known.empty() ? "" : "|") + std::string(n);
  return make_error(ErrorCode::kInvalidArgument, "unknown world family '" + std::string(name) + "' (one of " + known + ")");
}

std::span<const WorldFamily> all_families() { return kFamilies; }

std::string world_file_name(WorldFamily family, std::uint64_t seed) {
  return std::string(family_name(family)) + "_" + std::to_string(seed) + ".yaml";
}

Result<GeneratedWorld> generate_world(WorldFamily family, std::uint64_t seed, const WorldGenConfig& c) {
  if (auto s = check_config(c); !s) return Unexpected<Error>{s.error()};
  // One stream per (family, seed); a rejected draw continues the stream.
  Rng rng(seed * 0x9e3779b97f4a7c15ULL + static_cast<std::uint64_t>(family) + 1);
  for (int attempt = 1; attempt <= c.max_attempts; ++attempt) {
    Scenario s = draw_common(family, seed, rng, c);
    const ExactGeometry exact(s);
    const double need = c.clearance_m + c.endpoint_margin_m;
    if (exact.distance(s.start_position_m) < need || exact.distance(s.goal_position_m) < need) continue;
    const std::vector<Eigen::Vector3d> path = solvable_path(s, exact, c);
    if (path.size() < 2) continue;
    draw_start_motion(rng, c, exact, path, s);
    s.features = sample_surface_features(s);
    GeneratedWorld out;
    out.family = family;
    out.seed = seed;
    out.attempts = attempt;
    out.path_length_m = polyline_length(path);
    out.scenario = std::move(s);
    return out;
  }
  return make_error(ErrorCode::kUnreachable, "no solvable " + std::string(family_name(family)) + " world for seed " +
                                                 std::to_string(seed) + " in " + std::to_string(c.max_attempts) +
                                                 " draws");
}

}  // namespace apace

#pragma once
// A planning scenario: the room, its box obstacles, the visual features on textured
// surfaces, the start and goal, the vehicle's limits and the camera. Read from the YAML
// format documented in scenarios/README.md (a user-facing contract: names and units are
// stable). World frame ENU, metres, radians unless a name says otherwise (_deg, _px, _hz).
//
// Loading is strict: an unknown key, a missing required key, a wrong type, NaN/inf or a value
// out of range is an error naming the file and the key, e.g.
//   scenarios/x.yaml: world.resolution_m: must be in [0.02, 1], got 5
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "apace/core/error.hpp"

namespace apace {

enum class Texture { kNone, kRich, kGrid };

// "none", "rich", "grid": the names used in scenario files.
std::string_view texture_name(Texture texture);

// A box, axis-aligned except for a rotation of yaw_rad about +z through its centre.
struct BoxObstacle {
  std::string name;  // optional label, e.g. "grey_grid_box"; may be empty
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d size_m = Eigen::Vector3d::Ones();  // full edge lengths along the box axes
  double yaw_rad = 0;
  Texture texture = Texture::kNone;
};

struct CameraSpec {
  double hfov_deg = 86.0;
  double vfov_deg = 57.0;
  int width_px = 640;
  int height_px = 480;
  double rate_hz = 20.0;
  double depth_m = 5.0;
};

struct Scenario {
  std::string name;
  std::string source_path;  // the file it was loaded from (or the source name given to parse)

  Eigen::Vector3d world_min_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d world_max_m = Eigen::Vector3d::Ones();
  double resolution_m = 0.1;
  Texture walls_texture = Texture::kNone;  // the 6 inner faces of the world box

  std::vector<BoxObstacle> obstacles;

  double feature_density_per_m2 = 0;
  std::uint64_t feature_seed = 0;
  std::string features_file;  // resolved path (relative paths resolved against the file's folder); empty: sampled
  std::vector<Eigen::Vector3d> features;  // filled by load: sampled or read from features_file

  Eigen::Vector3d start_position_m = Eigen::Vector3d::Zero();
  double start_yaw_rad = 0;
  Eigen::Vector3d start_velocity_mps = Eigen::Vector3d::Zero();       // optional: mid-flight start
  Eigen::Vector3d start_acceleration_mps2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d goal_position_m = Eigen::Vector3d::Zero();

  double v_max_mps = 2.0;
  double a_max_mps2 = 2.5;
  double yaw_rate_max_radps = 1.57;

  CameraSpec camera;
};

// Most feature points a scenario may produce by sampling (a guard against a density that
// would exhaust memory); exceeding it is kCapacityExceeded.
inline constexpr std::size_t kMaxSampledFeatures = 2'000'000;

// Reads a scenario file; features.file is resolved against the file's folder.
Result<Scenario> load_scenario(const std::string& path);

// Parses scenario text. source_name prefixes error messages and becomes source_path;
// base_dir resolves a relative features.file ("" means the current directory).
Result<Scenario> parse_scenario(const std::string& text, const std::string& source_name,
                                const std::string& base_dir);

// Points drawn uniformly on every textured surface: the world box's 6 inner faces when
// walls_texture != none, then the 6 faces of each textured box in file order (faces in the
// order -x, +x, -y, +y, -z, +z of the box's own axes). Each face gets round(area * density)
// draws from one apace::Rng seeded with feature_seed; a draw is dropped if it lies more than
// 1 mm inside another obstacle (textured or not) or more than 1 mm outside the world box.
// Deterministic: the same scenario gives the same points, bit for bit.
std::vector<Eigen::Vector3d> sample_surface_features(const Scenario& s);

}  // namespace apace

// Reading scenario files. The format, ranges and defaults are documented in
// scenarios/README.md; keep the two in step.
#include "apace/scenario/scenario.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <system_error>

#include "apace/core/yaml_reader.hpp"
#include "surfaces.hpp"

namespace apace {
namespace {

// Ranges (scenarios/README.md lists the same numbers).
constexpr double kCoordMaxM = 1000.0;      // |world.min_m|, |world.max_m| per axis
constexpr double kWorldExtentMaxM = 200.0; // world.max_m - world.min_m per axis
constexpr double kPositionMaxM = 1e6;      // |start|, |goal|, |box centre| per axis
constexpr double kBoxSizeMaxM = 1000.0;
constexpr double kDoubleMax = std::numeric_limits<double>::max();
constexpr double kDefaultYawRateMaxRadps = 1.57;
constexpr double kStartRateMax = 30.0;     // |start.velocity_mps|, |start.acceleration_mps2| per axis

Texture read_texture(const YamlNode& node) {
  return node.choice<Texture>(
      {{"none", Texture::kNone}, {"rich", Texture::kRich}, {"grid", Texture::kGrid}});
}

std::string format_vec(const Eigen::Vector3d& v) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < 3; ++i) {
    std::array<char, 32> buf{};
    const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v[i]);
    if (i > 0) s += ", ";
    s.append(buf.data(), res.ptr);
  }
  return s + "]";
}

void read_world(const YamlNode& w, Scenario& s) {
  s.world_min_m = w.required("min_m").vec3(-kCoordMaxM, kCoordMaxM);
  const YamlNode max_node = w.required("max_m");
  s.world_max_m = max_node.vec3(-kCoordMaxM, kCoordMaxM);
  if (w.ok()) {
    const Eigen::Vector3d extent = s.world_max_m - s.world_min_m;
    if ((extent.array() <= 0.0).any()) {
      max_node.fail("must be greater than world.min_m on every axis, got extent " +
                    format_vec(extent));
    } else if ((extent.array() > kWorldExtentMaxM).any()) {
      max_node.fail("the world may extend at most 200 m per axis, got extent " +
                    format_vec(extent));
    }
  }
  s.resolution_m = w.required("resolution_m").number(0.02, 1.0);
  s.walls_texture = read_texture(w.required("walls_texture"));
  w.finish();
}

void read_obstacles(const YamlNode& list, Scenario& s) {
  if (!list.ok()) return;
  if (!list.is_sequence()) {
    list.fail("must be a list of boxes (write [] for none)", ErrorCode::kParseError);
    return;
  }
  s.obstacles.reserve(list.size());
  for (std::size_t i = 0; i < list.size() && list.ok(); ++i) {
    const YamlNode b = list.at(i);
    BoxObstacle box;
    if (const auto name = b.optional("name")) box.name = name->string();
    box.center_m = b.required("center_m").vec3(-kPositionMaxM, kPositionMaxM);
    box.size_m = b.required("size_m").vec3(0.0, kBoxSizeMaxM, Interval::kOpenMin);
    box.yaw_rad = b.required("yaw_rad").number(-kDoubleMax, kDoubleMax);
    box.texture = read_texture(b.required("texture"));
    b.finish();
    s.obstacles.push_back(std::move(box));
  }
}

void read_features(const YamlNode& f, Scenario& s) {
  s.feature_density_per_m2 = f.required("density_per_m2").number(0.0, 1000.0);
  s.feature_seed = static_cast<std::uint64_t>(
      f.required("seed").integer(0, std::numeric_limits<std::int64_t>::max()));
  if (const auto file = f.optional("file")) {
    s.features_file = file->string();
    if (f.ok() && s.features_file.empty()) file->fail("must name a CSV file, got ''");
  }
  f.finish();
}

void read_camera(const YamlNode& c, CameraSpec& cam) {
  cam.hfov_deg = c.required("hfov_deg").number(1.0, 179.0, Interval::kOpen);
  cam.vfov_deg = c.required("vfov_deg").number(1.0, 179.0, Interval::kOpen);
  cam.width_px = static_cast<int>(c.required("width_px").integer(16, 8192));
  cam.height_px = static_cast<int>(c.required("height_px").integer(16, 8192));
  cam.rate_hz = c.required("rate_hz").number(0.0, 1000.0, Interval::kOpenMin);
  cam.depth_m = c.required("depth_m").number(0.0, 100.0, Interval::kOpenMin);
  c.finish();
}

Status read_all(const YamlDoc& doc, Scenario& s) {
  if (!doc.ok()) return doc.status();
  const YamlNode root = doc.root();
  if (root.is_null()) {
    return make_error(ErrorCode::kParseError,
                      doc.source() + ": the file is empty, expected a scenario (see scenarios/README.md)");
  }

  // The version is read first so that a newer file reports its version, not its new keys.
  const YamlNode version = root.required("version");
  if (doc.ok()) {
    const std::string v = version.is_scalar() ? version.string() : std::string("a non-number");
    if (v != "1") version.fail("must be 1 (the only scenario format this build reads), got " + v);
  }
  s.name = root.required("name").string();
  if (doc.ok() && s.name.empty()) root.required("name").fail("must not be empty");

  read_world(root.required("world"), s);
  read_obstacles(root.required("obstacles"), s);
  read_features(root.required("features"), s);

  const YamlNode start = root.required("start");
  s.start_position_m = start.required("position_m").vec3(-kPositionMaxM, kPositionMaxM);
  s.start_yaw_rad = start.required("yaw_rad").number(-kDoubleMax, kDoubleMax);
  // Optional: a start in mid-flight, as a replan's is.
  if (const auto v = start.optional("velocity_mps")) s.start_velocity_mps = v->vec3(-kStartRateMax, kStartRateMax);
  if (const auto a = start.optional("acceleration_mps2")) {
    s.start_acceleration_mps2 = a->vec3(-kStartRateMax, kStartRateMax);
  }
  start.finish();

  const YamlNode goal = root.required("goal");
  s.goal_position_m = goal.required("position_m").vec3(-kPositionMaxM, kPositionMaxM);
  goal.finish();

  const YamlNode limits = root.required("limits");
  s.v_max_mps = limits.required("v_max_mps").number(0.0, 20.0, Interval::kOpenMin);
  s.a_max_mps2 = limits.required("a_max_mps2").number(0.0, 30.0, Interval::kOpenMin);
  s.yaw_rate_max_radps = limits.number_or("yaw_rate_max_radps", kDefaultYawRateMaxRadps, 0.0,
                                          10.0, Interval::kOpenMin);
  limits.finish();

  read_camera(root.required("camera"), s.camera);
  root.finish();
  return doc.status();
}

std::string trim(std::string_view t) {
  const auto first = t.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  const auto last = t.find_last_not_of(" \t\r");
  return std::string(t.substr(first, last - first + 1));
}

bool parse_finite(std::string_view t, double& out) {
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  if (t.empty()) return false;
  const auto res = std::from_chars(t.data(), t.data() + t.size(), out);
  return res.ec == std::errc() && res.ptr == t.data() + t.size() && std::isfinite(out);
}

// Reads "x_m,y_m,z_m" lines; a header "x_m,y_m,z_m" may be the first line; blank lines and
// lines starting with '#' are skipped.
Result<std::vector<Eigen::Vector3d>> read_feature_csv(const std::string& scenario_source,
                                                      const std::string& file) {
  const std::string prefix = scenario_source + ": features.file: ";
  std::string text;
  {
    std::error_code ec;
    if (std::filesystem::is_directory(file, ec)) {
      return make_error(ErrorCode::kIoError, prefix + "cannot read '" + file + "': is a directory");
    }
    std::ifstream in(file, std::ios::binary);
    if (!in) {
      return make_error(ErrorCode::kIoError,
                        prefix + "cannot read '" + file + "': no such file or not readable");
    }
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    if (in.bad()) return make_error(ErrorCode::kIoError, prefix + "cannot read '" + file + "'");
  }

  std::vector<Eigen::Vector3d> points;
  std::size_t line_no = 0;
  bool seen_content = false;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    const std::string line = trim(std::string_view(text).substr(pos, end - pos));
    pos = end + 1;
    ++line_no;
    if (line.empty() || line.front() == '#') continue;

    std::array<std::string, 3> fields;
    std::size_t count = 0;
    std::size_t start = 0;
    bool too_many = false;
    while (true) {
      const std::size_t comma = line.find(',', start);
      const std::string field =
          trim(std::string_view(line).substr(start, comma == std::string::npos ? std::string::npos
                                                                                 : comma - start));
      if (count < 3) {
        fields[count] = field;
      } else {
        too_many = true;
      }
      ++count;
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    const bool first = !seen_content;
    seen_content = true;
    if (first && count == 3 && fields[0] == "x_m" && fields[1] == "y_m" && fields[2] == "z_m") {
      continue;  // header
    }
    Eigen::Vector3d p;
    bool good = count == 3 && !too_many;
    for (std::size_t k = 0; k < 3 && good; ++k) {
      good = parse_finite(fields[k], p[static_cast<Eigen::Index>(k)]);
    }
    if (!good) {
      const std::string shown = line.size() > 80 ? line.substr(0, 80) + "..." : line;
      return make_error(ErrorCode::kParseError,
                        prefix + file + ":" + std::to_string(line_no) +
                            ": expected 3 finite numbers x_m,y_m,z_m, got '" + shown + "'");
    }
    points.push_back(p);
  }
  return points;
}

Result<Scenario> finish_scenario(const YamlDoc& doc, const std::string& source_name,
                                 const std::string& base_dir) {
  Scenario s;
  s.source_path = source_name;
  if (auto status = read_all(doc, s); !status) return Unexpected<Error>{status.error()};

  if (!s.features_file.empty()) {
    std::filesystem::path p(s.features_file);
    if (p.is_relative() && !base_dir.empty()) p = std::filesystem::path(base_dir) / p;
    s.features_file = p.lexically_normal().string();
    auto points = read_feature_csv(source_name, s.features_file);
    if (!points) return Unexpected<Error>{std::move(points).error()};
    s.features = std::move(*points);
    return s;
  }

  const double planned = scenario_detail::planned_feature_draws(s);
  if (planned > static_cast<double>(kMaxSampledFeatures)) {
    return make_error(ErrorCode::kCapacityExceeded,
                      source_name + ": features.density_per_m2: would sample " +
                          std::to_string(static_cast<long long>(planned)) +
                          " points on the textured surfaces, more than the limit of " +
                          std::to_string(kMaxSampledFeatures) + "; lower the density");
  }
  s.features = sample_surface_features(s);
  return s;
}

}  // namespace

Result<Scenario> parse_scenario(const std::string& text, const std::string& source_name,
                                const std::string& base_dir) {
  return finish_scenario(YamlDoc::from_string(text, source_name), source_name, base_dir);
}

Result<Scenario> load_scenario(const std::string& path) {
  const std::string base_dir = std::filesystem::path(path).parent_path().string();
  return finish_scenario(YamlDoc::from_file(path), path, base_dir);
}

}  // namespace apace

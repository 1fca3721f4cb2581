#include "apace/scenario/scenario_writer.hpp"

#include <array>
#include <charconv>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace apace {
namespace {

std::string num(double v) {
  std::array<char, 32> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  std::string s(buf.data(), res.ptr);
  // A YAML reader takes "2" as an integer-looking number either way; keep a decimal point so
  // the file reads as the floating-point value it is.
  if (s.find_first_of(".eE") == std::string::npos && s != "nan" && s != "inf" && s != "-inf") s += ".0";
  return s;
}

std::string vec(const Eigen::Vector3d& v) { return "[" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + "]"; }

// Names are written quoted, so any text survives (YAML double-quoted escapes).
std::string quoted(std::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      std::array<char, 8> buf{};
      std::snprintf(buf.data(), buf.size(), "\\x%02x", static_cast<unsigned char>(c));
      out += buf.data();
    } else {
      out += c;
    }
  }
  return out + "\"";
}

}  // namespace

std::string format_scenario_yaml(const Scenario& s, std::string_view comment) {
  std::ostringstream os;
  if (!comment.empty()) {
    std::istringstream lines{std::string(comment)};
    for (std::string line; std::getline(lines, line);) os << (line.empty() ? "#" : "# " + line) << "\n";
  }
  os << "version: 1\n";
  os << "name: " << quoted(s.name) << "\n";
  os << "world: {min_m: " << vec(s.world_min_m) << ", max_m: " << vec(s.world_max_m)
     << ", resolution_m: " << num(s.resolution_m) << ", walls_texture: " << texture_name(s.walls_texture) << "}\n";
  if (s.obstacles.empty()) {
    os << "obstacles: []\n";
  } else {
    os << "obstacles:\n";
    for (const BoxObstacle& b : s.obstacles) {
      os << "  - {name: " << quoted(b.name) << ", center_m: " << vec(b.center_m) << ", size_m: " << vec(b.size_m)
         << ", yaw_rad: " << num(b.yaw_rad) << ", texture: " << texture_name(b.texture) << "}\n";
    }
  }
  os << "features: {density_per_m2: " << num(s.feature_density_per_m2) << ", seed: " << s.feature_seed;
  if (!s.features_file.empty()) os << ", file: " << quoted(s.features_file);
  os << "}\n";
  os << "start: {position_m: " << vec(s.start_position_m) << ", yaw_rad: " << num(s.start_yaw_rad);
  if (!s.start_velocity_mps.isZero(0.0)) os << ", velocity_mps: " << vec(s.start_velocity_mps);
  if (!s.start_acceleration_mps2.isZero(0.0)) os << ", acceleration_mps2: " << vec(s.start_acceleration_mps2);
  os << "}\n";
  os << "goal: {position_m: " << vec(s.goal_position_m) << "}\n";
  os << "limits: {v_max_mps: " << num(s.v_max_mps) << ", a_max_mps2: " << num(s.a_max_mps2)
     << ", yaw_rate_max_radps: " << num(s.yaw_rate_max_radps) << "}\n";
  const CameraSpec& c = s.camera;
  os << "camera: {hfov_deg: " << num(c.hfov_deg) << ", vfov_deg: " << num(c.vfov_deg) << ", width_px: " << c.width_px
     << ", height_px: " << c.height_px << ", rate_hz: " << num(c.rate_hz) << ", depth_m: " << num(c.depth_m) << "}\n";
  return os.str();
}

Status write_scenario_file(const std::string& path, const Scenario& scenario, std::string_view comment) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) return make_error(ErrorCode::kIoError, "cannot write " + path);
  f << format_scenario_yaml(scenario, comment);
  f.close();
  if (!f) return make_error(ErrorCode::kIoError, "write failed: " + path);
  return {};
}

}  // namespace apace

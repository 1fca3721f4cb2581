#pragma once
// The HIL tests' world: a small textured room with one box, and the harness's process config
// on it (apace-sim renders it, apace-vio tracks it).
#include <fstream>
#include <string>

#include "rt_process_harness.hpp"

namespace apace::rt::testing {

inline constexpr const char* kScenario = R"(version: 1
name: hil_textured_room
world: {min_m: [-5.0, -3.0, 0.0], max_m: [5.0, 3.0, 3.0], resolution_m: 0.1, walls_texture: rich}
obstacles:
  - {name: box, center_m: [0.0, 1.2, 0.75], size_m: [0.8, 0.8, 1.5], yaw_rad: 0.0, texture: rich}
features: {density_per_m2: 5.0, seed: 1}
start: {position_m: [-2.5, 0.0, 1.3], yaw_rad: 0.0}
goal: {position_m: [2.0, 0.0, 1.3]}
limits: {v_max_mps: 0.6, a_max_mps2: 0.8, yaw_rate_max_radps: 0.5}
camera: {hfov_deg: 86.0, vfov_deg: 57.0, width_px: 640, height_px: 480, rate_hz: 15.0, depth_m: 5.0}
)";

// The harness's process config on the textured room (written beside it) with `vio_extra`
// (YAML appended at the top level) and the given setpoint odometry age; returns its path.
inline std::string write_hil_config(ProcessHarness& h, std::uint32_t domain, const std::string& vio_extra,
                                    const std::string& odometry_age_s = "0.3") {
  const std::string src = APACE_SOURCE_DIR;
  const auto scenario_path = h.dir() / "hil_room.yaml";
  std::ofstream(scenario_path) << kScenario;
  std::string text = ProcessHarness::read(
      h.write_config(domain, vio_extra + "  calibration: " + src + "/config/camera_calibration.yaml\n"));
  const std::string paper = src + "/scenarios/paper_room.yaml";
  text.replace(text.find(paper), paper.size(), scenario_path.string());
  const std::string age = "max_odometry_age_s: 0.3";
  text.replace(text.find(age), age.size(), "max_odometry_age_s: " + odometry_age_s);
  const auto path = (h.dir() / "rt-hil.yaml").string();
  std::ofstream(path) << text;
  return path;
}

}  // namespace apace::rt::testing

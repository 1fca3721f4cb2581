#pragma once
// The real-time processes' configuration (config/rt.yaml documents every key). Strict:
// unknown keys and out-of-range values are errors naming the key and the file. Relative
// paths are resolved against the folder of the file that names them.
#include <cstdint>
#include <string>

#include "apace/core/error.hpp"

namespace apace::rt {

struct DdsSettings {
  std::uint32_t domain_id = 0;
  std::string udp_config;   // Cyclone XML for UDP (loopback for tests, the vehicle's interface in deployment)
  std::string shm_config;   // Cyclone XML with SharedMemory enabled
  bool shared_memory = false;
  std::string roudi_config; // iox-roudi -c FILE (apace-launch --shm); default roudi.toml beside this file
  bool operator==(const DdsSettings&) const = default;
};

// estimator window: its sliding-window bundle adjustment (modules/vio sliding_window_ba.hpp).
struct VioWindowSettings {
  int keyframes = 8;           // poses in the window
  int max_iterations = 8;      // solver iterations per keyframe
  int keyframe_interval = 4;   // a measured frame this many frames after the last keyframe is one
  bool marginalize = false;    // marginalize the keyframe leaving the window (false: fixed-lag drop)
  bool operator==(const VioWindowSettings&) const = default;
};

// After a loss the VO tries the map from before it for a while (modules/vio stereo_vo.hpp).
struct VioRelocalizationSettings {
  double max_s = 0.5;             // this long after the last measured frame (0: never)
  bool window_landmarks = true;   // the window keyframes' landmarks too, not only the last frame's
  bool operator==(const VioRelocalizationSettings&) const = default;
};

struct VioSettings {
  // simulated (perfect tracking of the last setpoint + noise) | camera_topic | directory | v4l2
  // (the last three: visual odometry, modules/vio StereoVo, on stereo pairs from that source)
  std::string source = "simulated";
  double rate_hz = 100.0;            // simulated: odometry rate; visual: how often the frame source is polled
  double position_noise_m = 0.0;     // simulated: standard deviation per axis
  double velocity_noise_mps = 0.0;
  std::uint64_t seed = 1;
  std::string calibration;           // visual sources: OpenCV calibration YAML; default camera_calibration.yaml beside this file
  std::string directory;             // source directory: the recorded sequence (layout in stereo_frame_source.hpp)
  std::string device = "/dev/video0";  // source v4l2
  // Visual sources: window (motion prior + sliding-window bundle adjustment) | prior (motion
  // prior, no back end) | frame_to_map (neither); see modules/vio/stereo_vo.hpp.
  std::string estimator = "window";
  VioWindowSettings window;
  VioRelocalizationSettings relocalization;  // estimators window and prior
  // Visual sources: the body rates of rt/apace/imu turn the prediction between frames (the
  // rotation through a loss included); without samples the constant-rate prediction stays.
  bool gyro = true;
  // Visual sources, estimator window: off | on (the accelerometer and gyroscope of rt/apace/imu
  // preintegrated between keyframes and fused in the bundle adjustment; needs gyro).
  std::string imu = "off";
  // Visual sources: OpenCV's worker threads in apace-vio (0: OpenCV's default, one per core).
  // One: on two cores shared with the planner the pool's split work waits for a busy core
  // (front end p99 18.8 ms against 9.1 ms single-threaded, docs/PERFORMANCE.md).
  int opencv_threads = 1;
  bool operator==(const VioSettings&) const = default;
};

// apace-sim (hil/): the simulated vehicle and camera for hardware-in-the-loop runs.
struct SimSettings {
  double camera_rate_hz = 0.0;       // rendered stereo pairs per second; 0: the scenario's camera rate
  double image_noise_sigma = 2.0;    // grey levels, fresh per image
  double disturbance_sigma_mps2 = 0.3;  // the vehicle's random force disturbance
  std::uint64_t seed = 1;            // disturbance and image noise
  std::uint64_t texture_seed = 1;    // scene texture
  // Where the setpoints come from: dds (rt/apace/setpoint) or cyphal (the simulated
  // autopilot on setpoint.link.cyphal's interface: apace.SetpointNed in, heartbeats out).
  std::string setpoint_input = "dds";
  bool imu = true;                   // a simulated IMU (hil/imu_sim) on rt/apace/imu, one sample per vehicle step
  bool operator==(const SimSettings&) const = default;
};

struct PlannerSettings {
  std::string method = "apace";      // apace | paw | pag (make_planner)
  std::string planner_config;        // planner YAML; empty: built-in defaults
  double replan_period_s = 0.5;
  double expected_latency_s = 0.1;   // a new trajectory starts this long after planning begins
  double goal_tolerance_m = 0.2;     // closer than this at rest: no new plan
  double max_start_deviation_m = 0.5;  // current trajectory further than this from odometry: plan from odometry
  bool operator==(const PlannerSettings&) const = default;
};

// setpoint.link: where apace-setpoint hands each setpoint besides rt/apace/setpoint. Plain
// values only: the links themselves live in drivers/ (rt never depends on drivers/).
struct CyphalLinkSettings {
  std::string interface = "can0";      // SocketCAN interface or unix:PATH (apace-can bus)
  std::uint8_t node_id = 42;           // ours
  std::uint8_t autopilot_node_id = 1;  // whose heartbeat is tracked
  std::uint16_t subject_id = 1200;     // apace.SetpointNed
  int mtu = 64;                        // 64 CAN FD, 8 classic CAN
  bool operator==(const CyphalLinkSettings&) const = default;
};
struct Px4LinkSettings {
  std::string topic_namespace;         // "" or e.g. "px4_1" (multi-vehicle: /px4_1/fmu/...)
  std::string topic_suffix;            // "" for PX4 v1.15 message names; e.g. "_v1" for newer
  double offboard_rate_hz = 10.0;      // OffboardControlMode; PX4 needs more than 2 Hz
  double status_timeout_s = 1.0;       // vehicle_status older: stale; twice this: lost
  bool operator==(const Px4LinkSettings&) const = default;
};
struct LinkSettings {
  std::string kind = "none";           // none | cyphal | px4
  double status_rate_hz = 10.0;        // rt/apace/autopilot/status
  CyphalLinkSettings cyphal;
  Px4LinkSettings px4;
  bool operator==(const LinkSettings&) const = default;
};

// The flight state machine in apace-planner (modules/guidance flight_state.hpp).
struct FlightSettings {
  // none: no autopilot link input (the autopilot is taken as connected, armed, in offboard
  // and airborne); autopilot_status: rt/apace/autopilot/status from apace-setpoint's link.
  std::string autopilot_link = "none";
  double link_timeout_s = 0.5;
  double estimator_timeout_s = 0.5;      // no tracking odometry this long (stale, or lost all along): estimator lost
  double planner_timeout_s = 1.0;        // tracking without a new valid trajectory this long: hold
  double estimator_land_after_s = 2.0;   // airborne with the estimator lost this long: land
  bool operator==(const FlightSettings&) const = default;
};

struct SetpointSettings {
  double rate_hz = 100.0;
  double max_trajectory_age_s = 1.0;
  double max_odometry_age_s = 0.2;
  double max_jump_m = 0.5;             // largest discontinuity stepped over
  double rejoin_speed_mps = 1.0;       // closing speed towards a trajectory further than max_jump_m
  double max_rejoin_distance_m = 1.5;  // a trajectory further than this from the setpoints: hold
  double hold_deceleration_mps2 = 3.0; // a hold brakes a moving setpoint stream this hard, then stands
  LinkSettings link;
  bool operator==(const SetpointSettings&) const = default;
};

// Where the processes' loops take their time from (clocked_loop.hpp).
struct ClockSettings {
  // monotonic: CLOCK_MONOTONIC periodic loops (flight); lockstep: the simulated clock of a
  // conductor (apace-replay --deterministic) on rt/apace/clock, with reliable QoS on every
  // topic and the planner on iteration budgets only (deterministic replay).
  std::string source = "monotonic";
  double timeout_s = 30.0;  // lockstep: no Clock_ or a required input this long: exit 1
  bool operator==(const ClockSettings&) const = default;
};

// apace-launch: optional processes.
struct LaunchSettings {
  bool sim = false;                  // also start apace-sim (hardware-in-the-loop runs; vio.source camera_topic)
  std::string cyphal_bus;            // unix:PATH: start `apace-can bus unix:PATH` before the processes; empty: none
  bool operator==(const LaunchSettings&) const = default;
};

struct ProcessConfig {
  std::string source_path;
  std::string scenario;              // map + feature cloud (planner) and start pose (simulated VIO)
  std::string schedule;              // config/schedule.yaml; empty: no real-time settings
  std::string log_dir = "out/rt";    // histograms at shutdown (relative: to the working directory)
  double status_period_s = 1.0;      // loop status topic
  DdsSettings dds;
  VioSettings vio;
  SimSettings sim;
  PlannerSettings planner;
  FlightSettings flight;
  LaunchSettings launch;
  SetpointSettings setpoint;
  ClockSettings clock;
  bool operator==(const ProcessConfig&) const = default;
};

Result<ProcessConfig> load_process_config(const std::string& path);
Result<ProcessConfig> parse_process_config(const std::string& text, const std::string& source_name,
                                           const std::string& base_dir);
// The whole config as YAML that parse_process_config reads back equal (but for source_path):
// every key of config/rt.yaml, paths as stored (i.e. resolved), strings double-quoted with
// escapes; optional paths that are empty (schedule, launch.cyphal_bus, vio.directory,
// planner.planner_config) are left out. A key added to the reader must be added here.
std::string format_process_config_yaml(const ProcessConfig& config);

}  // namespace apace::rt

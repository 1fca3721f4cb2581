#include "apace/rt/process_config.hpp"

#include <cctype>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "apace/core/yaml_reader.hpp"

namespace apace::rt {

namespace {
std::string resolve(const std::string& p, const std::string& base_dir) {
  if (p.empty() || std::filesystem::path(p).is_absolute() || base_dir.empty()) return p;
  return (std::filesystem::path(base_dir) / p).lexically_normal().string();
}

bool plain_name(const std::string& s) {
  for (const char ch : s)
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '_') return false;
  return true;
}

// setpoint.link (the values only; drivers/ builds the link from them).
void read_link(const YamlNode& n, LinkSettings& l) {
  if (auto k = n.optional("kind"))
    l.kind = k->choice<std::string>({{"none", "none"}, {"cyphal", "cyphal"}, {"px4", "px4"}});
  l.status_rate_hz = n.number_or("status_rate_hz", l.status_rate_hz, 0.5, 100.0);
  if (auto cy = n.optional("cyphal")) {
    if (auto i = cy->optional("interface")) {
      l.cyphal.interface = i->string();
      if (l.cyphal.interface.empty() || l.cyphal.interface == "unix:") i->fail("must name a CAN interface or unix:PATH");
    }
    if (auto v = cy->optional("node_id")) l.cyphal.node_id = static_cast<std::uint8_t>(v->integer(0, 127));
    if (auto v = cy->optional("autopilot_node_id")) {
      l.cyphal.autopilot_node_id = static_cast<std::uint8_t>(v->integer(0, 127));
      if (l.cyphal.autopilot_node_id == l.cyphal.node_id) v->fail("must differ from node_id");
    }
    if (auto v = cy->optional("subject_id")) {
      l.cyphal.subject_id = static_cast<std::uint16_t>(v->integer(0, 8191));
      if (l.cyphal.subject_id == 7509) v->fail("7509 is uavcan.node.Heartbeat's subject");
    }
    if (auto v = cy->optional("mtu")) l.cyphal.mtu = v->choice<int>({{"64", 64}, {"8", 8}});
    cy->finish();
  }
  if (auto px = n.optional("px4")) {
    if (auto v = px->optional("namespace")) {
      l.px4.topic_namespace = v->string();
      if (!plain_name(l.px4.topic_namespace)) v->fail("letters, digits and '_' only");
    }
    if (auto v = px->optional("topic_suffix")) {
      l.px4.topic_suffix = v->string();
      const std::string& t = l.px4.topic_suffix;
      if (!t.empty() && (t[0] != '_' || !plain_name(t))) v->fail("empty or '_' then letters/digits (e.g. _v1)");
    }
    l.px4.offboard_rate_hz = px->number_or("offboard_rate_hz", l.px4.offboard_rate_hz, 2.5, 100.0);
    l.px4.status_timeout_s = px->number_or("status_timeout_s", l.px4.status_timeout_s, 0.1, 10.0);
    px->finish();
  }
  n.finish();
}

void read_vio_window(const YamlNode& w, VioWindowSettings& s) {
  if (auto v = w.optional("keyframes")) s.keyframes = static_cast<int>(v->integer(2, 64));
  if (auto v = w.optional("max_iterations")) s.max_iterations = static_cast<int>(v->integer(1, 100));
  if (auto v = w.optional("keyframe_interval")) s.keyframe_interval = static_cast<int>(v->integer(1, 100));
  if (auto v = w.optional("marginalize")) s.marginalize = v->boolean();
  w.finish();
}

void read_vio_relocalization(const YamlNode& r, VioRelocalizationSettings& s) {
  s.max_s = r.number_or("max_s", s.max_s, 0.0, 5.0);
  if (auto v = r.optional("window_landmarks")) s.window_landmarks = v->boolean();
  r.finish();
}

void read_dds_section(const YamlNode& dds, ProcessConfig& c, const std::string& base_dir) {
  c.dds.domain_id = static_cast<std::uint32_t>(dds.number_or("domain_id", 0, 0, 230));
  c.dds.udp_config = resolve(dds.required("udp_config").string(), base_dir);
  c.dds.shm_config = resolve(dds.required("shm_config").string(), base_dir);
  if (auto n = dds.optional("shared_memory")) c.dds.shared_memory = n->boolean();
  c.dds.roudi_config = resolve("roudi.toml", base_dir);
  if (auto n = dds.optional("roudi_config")) c.dds.roudi_config = resolve(n->string(), base_dir);
  dds.finish();
}

void read_vio_section(const YamlNode& vio, ProcessConfig& c, const std::string& base_dir) {
  if (auto n = vio.optional("source"))
    c.vio.source = n->choice<std::string>({{"simulated", "simulated"}, {"camera_topic", "camera_topic"},
                                           {"directory", "directory"}, {"v4l2", "v4l2"}});
  c.vio.rate_hz = vio.number_or("rate_hz", c.vio.rate_hz, 1.0, 1000.0);
  c.vio.position_noise_m = vio.number_or("position_noise_m", c.vio.position_noise_m, 0.0, 1.0);
  c.vio.velocity_noise_mps = vio.number_or("velocity_noise_mps", c.vio.velocity_noise_mps, 0.0, 1.0);
  if (auto n = vio.optional("seed")) c.vio.seed = static_cast<std::uint64_t>(n->integer(0, INT64_MAX));
  if (auto n = vio.optional("calibration")) c.vio.calibration = resolve(n->string(), base_dir);
  if (auto n = vio.optional("directory")) c.vio.directory = resolve(n->string(), base_dir);
  if (auto n = vio.optional("device")) c.vio.device = n->string();
  if (auto n = vio.optional("estimator"))
    c.vio.estimator = n->choice<std::string>({{"window", "window"}, {"prior", "prior"}, {"frame_to_map", "frame_to_map"}});
  if (auto w = vio.optional("window")) read_vio_window(*w, c.vio.window);
  if (auto r = vio.optional("relocalization")) read_vio_relocalization(*r, c.vio.relocalization);
  if (auto n = vio.optional("gyro")) c.vio.gyro = n->boolean();
  if (auto n = vio.optional("imu")) c.vio.imu = n->choice<std::string>({{"off", "off"}, {"on", "on"}});
  if (auto n = vio.optional("opencv_threads")) c.vio.opencv_threads = static_cast<int>(n->integer(0, 64));
  vio.finish();
}

void read_sim_section(const YamlNode& sim, ProcessConfig& c) {
  c.sim.camera_rate_hz = sim.number_or("camera_rate_hz", c.sim.camera_rate_hz, 0.0, 120.0);
  c.sim.image_noise_sigma = sim.number_or("image_noise_sigma", c.sim.image_noise_sigma, 0.0, 50.0);
  c.sim.disturbance_sigma_mps2 = sim.number_or("disturbance_sigma_mps2", c.sim.disturbance_sigma_mps2, 0.0, 5.0);
  if (auto n = sim.optional("seed")) c.sim.seed = static_cast<std::uint64_t>(n->integer(0, INT64_MAX));
  if (auto n = sim.optional("texture_seed")) c.sim.texture_seed = static_cast<std::uint64_t>(n->integer(0, INT64_MAX));
  if (auto n = sim.optional("imu")) c.sim.imu = n->boolean();
  if (auto n = sim.optional("setpoint_input"))
    c.sim.setpoint_input = n->choice<std::string>({{"dds", "dds"}, {"cyphal", "cyphal"}});
  sim.finish();
}

void read_planner_section(const YamlNode& pl, ProcessConfig& c, const std::string& base_dir) {
  if (auto n = pl.optional("method"))
    c.planner.method = n->choice<std::string>({{"apace", "apace"}, {"paw", "paw"}, {"pag", "pag"}});
  if (auto n = pl.optional("planner_config")) c.planner.planner_config = resolve(n->string(), base_dir);
  c.planner.replan_period_s = pl.number_or("replan_period_s", c.planner.replan_period_s, 0.05, 10.0);
  c.planner.expected_latency_s = pl.number_or("expected_latency_s", c.planner.expected_latency_s, 0.0, 1.0);
  c.planner.goal_tolerance_m = pl.number_or("goal_tolerance_m", c.planner.goal_tolerance_m, 0.01, 5.0);
  c.planner.max_start_deviation_m =
      pl.number_or("max_start_deviation_m", c.planner.max_start_deviation_m, 0.01, 10.0);
  pl.finish();
}

void read_launch_section(const YamlNode& la, ProcessConfig& c) {
  if (auto n = la.optional("sim")) c.launch.sim = n->boolean();
  if (auto n = la.optional("cyphal_bus")) {
    c.launch.cyphal_bus = n->string();
    if (c.launch.cyphal_bus.rfind("unix:", 0) != 0 || c.launch.cyphal_bus.size() == 5) n->fail("must be unix:PATH");
  }
  la.finish();
}

void read_flight_section(const YamlNode& fl, ProcessConfig& c) {
  if (auto n = fl.optional("autopilot_link")) c.flight.autopilot_link =
      n->choice<std::string>({{"none", "none"}, {"autopilot_status", "autopilot_status"}});
  c.flight.link_timeout_s = fl.number_or("link_timeout_s", c.flight.link_timeout_s, 0.01, 10.0);
  c.flight.estimator_timeout_s = fl.number_or("estimator_timeout_s", c.flight.estimator_timeout_s, 0.01, 10.0);
  c.flight.planner_timeout_s = fl.number_or("planner_timeout_s", c.flight.planner_timeout_s, 0.05, 60.0);
  c.flight.estimator_land_after_s = fl.number_or("estimator_land_after_s", c.flight.estimator_land_after_s, 0.0, 60.0);
  fl.finish();
}

void read_setpoint_section(const YamlNode& sp, ProcessConfig& c) {
  c.setpoint.rate_hz = sp.number_or("rate_hz", c.setpoint.rate_hz, 1.0, 1000.0);
  c.setpoint.max_trajectory_age_s = sp.number_or("max_trajectory_age_s", c.setpoint.max_trajectory_age_s, 0.01, 60.0);
  c.setpoint.max_odometry_age_s = sp.number_or("max_odometry_age_s", c.setpoint.max_odometry_age_s, 0.005, 10.0);
  c.setpoint.max_jump_m = sp.number_or("max_jump_m", c.setpoint.max_jump_m, 0.001, 10.0);
  c.setpoint.rejoin_speed_mps = sp.number_or("rejoin_speed_mps", c.setpoint.rejoin_speed_mps, 0.05, 5.0);
  c.setpoint.max_rejoin_distance_m =
      sp.number_or("max_rejoin_distance_m", c.setpoint.max_rejoin_distance_m, 0.01, 5.0);
  c.setpoint.hold_deceleration_mps2 =
      sp.number_or("hold_deceleration_mps2", c.setpoint.hold_deceleration_mps2, 0.2, 20.0);
  if (auto link = sp.optional("link")) read_link(*link, c.setpoint.link);
  sp.finish();
}

void read_clock_section(const YamlNode& cl, ProcessConfig& c) {
  if (auto n = cl.optional("source"))
    c.clock.source = n->choice<std::string>({{"monotonic", "monotonic"}, {"lockstep", "lockstep"}});
  c.clock.timeout_s = cl.number_or("timeout_s", c.clock.timeout_s, 0.1, 3600.0);
  cl.finish();
}

// The rules between keys of different sections.
Status check_consistency(const ProcessConfig& c) {
  if (c.vio.source == "directory" && c.vio.directory.empty())
    return make_error(ErrorCode::kInvalidArgument, c.source_path + ": vio.directory: required when vio.source is directory");
  if (c.vio.imu == "on" && (!c.vio.gyro || c.vio.estimator != "window"))
    return make_error(ErrorCode::kInvalidArgument,
                      c.source_path + ": vio.imu: on needs vio.gyro: true and vio.estimator: window (the back end fuses it)");
  if (c.sim.setpoint_input == "cyphal" && c.setpoint.link.kind != "cyphal")
    return make_error(ErrorCode::kInvalidArgument,
                      c.source_path + ": sim.setpoint_input: cyphal needs setpoint.link.kind: cyphal (the interface it joins)");
  if (c.setpoint.max_trajectory_age_s <= c.planner.replan_period_s)
    return make_error(ErrorCode::kInvalidArgument,
                      c.source_path + ": setpoint.max_trajectory_age_s: must exceed planner.replan_period_s (" +
                          std::to_string(c.planner.replan_period_s) + "), got " +
                          std::to_string(c.setpoint.max_trajectory_age_s));
  // The planner's restart from the odometry and the setpoint rejoin are one rule: a restart
  // (a trajectory about max_start_deviation_m or more from the setpoints) must be within
  // reach of the rejoin, and one closing step must stay below the step bound.
  if (c.planner.max_start_deviation_m >= c.setpoint.max_rejoin_distance_m)
    return make_error(ErrorCode::kInvalidArgument,
                      c.source_path + ": planner.max_start_deviation_m (" + std::to_string(c.planner.max_start_deviation_m) +
                          "): must be below setpoint.max_rejoin_distance_m (" +
                          std::to_string(c.setpoint.max_rejoin_distance_m) + ")");
  if (c.setpoint.max_jump_m > c.setpoint.max_rejoin_distance_m)
    return make_error(ErrorCode::kInvalidArgument,
                      c.source_path + ": setpoint.max_jump_m (" + std::to_string(c.setpoint.max_jump_m) +
                          "): must not exceed setpoint.max_rejoin_distance_m (" +
                          std::to_string(c.setpoint.max_rejoin_distance_m) + ")");
  if (c.setpoint.rejoin_speed_mps / c.setpoint.rate_hz > c.setpoint.max_jump_m)
    return make_error(ErrorCode::kInvalidArgument,
                      c.source_path + ": setpoint.rejoin_speed_mps (" + std::to_string(c.setpoint.rejoin_speed_mps) +
                          "): one period's closing step (/ setpoint.rate_hz) exceeds setpoint.max_jump_m (" +
                          std::to_string(c.setpoint.max_jump_m) + ")");
  return {};
}

Result<ProcessConfig> read(YamlDoc doc, const std::string& base_dir) {
  ProcessConfig c;
  c.source_path = doc.source();
  const YamlNode root = doc.root();
  root.required("version").integer(1, 1);
  c.scenario = resolve(root.required("scenario").string(), base_dir);
  if (auto n = root.optional("schedule")) c.schedule = resolve(n->string(), base_dir);
  if (auto n = root.optional("log_dir")) c.log_dir = n->string();
  c.status_period_s = root.number_or("status_period_s", c.status_period_s, 0.05, 60.0);

  read_dds_section(root.required("dds"), c, base_dir);

  if (auto vio = root.optional("vio")) read_vio_section(*vio, c, base_dir);
  if (c.vio.calibration.empty()) c.vio.calibration = resolve("camera_calibration.yaml", base_dir);
  if (auto sim = root.optional("sim")) read_sim_section(*sim, c);
  if (auto pl = root.optional("planner")) read_planner_section(*pl, c, base_dir);
  if (auto la = root.optional("launch")) read_launch_section(*la, c);
  if (auto fl = root.optional("flight")) read_flight_section(*fl, c);
  if (auto sp = root.optional("setpoint")) read_setpoint_section(*sp, c);
  if (auto cl = root.optional("clock")) read_clock_section(*cl, c);
  root.finish();
  if (!doc.ok()) return Unexpected<Error>{doc.error()};
  if (auto s = check_consistency(c); !s) return Unexpected<Error>{s.error()};
  return c;
}
}  // namespace

Result<ProcessConfig> parse_process_config(const std::string& text, const std::string& source_name,
                                           const std::string& base_dir) {
  return read(YamlDoc::from_string(text, source_name), base_dir);
}

Result<ProcessConfig> load_process_config(const std::string& path) {
  // Paths in the file are relative to it; made absolute here, because the processes that read
  // them may run in another directory than the one the file was named from.
  std::error_code ec;
  const std::filesystem::path absolute = std::filesystem::absolute(path, ec);
  return read(YamlDoc::from_file(path), (ec ? std::filesystem::path(path) : absolute).parent_path().string());
}

namespace {
// A YAML double-quoted scalar: any string (paths may hold quotes, backslashes, '#', ': ').
std::string q(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    const auto u = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (u < 0x20 || u == 0x7f) {
      char e[8];
      std::snprintf(e, sizeof e, "\\x%02x", u);
      out += e;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}
// Enough digits to read back as the same double.
std::string n(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}
std::string b(bool v) { return v ? "true" : "false"; }
}  // namespace

// The writer of what read() reads, key for key in the same sections.
std::string format_process_config_yaml(const ProcessConfig& c) {
  std::ostringstream y;
  y << "version: 1\nscenario: " << q(c.scenario) << "\n";
  if (!c.schedule.empty()) y << "schedule: " << q(c.schedule) << "\n";
  y << "log_dir: " << q(c.log_dir) << "\nstatus_period_s: " << n(c.status_period_s) << "\n"
    << "clock:\n  source: " << c.clock.source << "\n  timeout_s: " << n(c.clock.timeout_s) << "\n"
    << "launch:\n  sim: " << b(c.launch.sim) << "\n";
  if (!c.launch.cyphal_bus.empty()) y << "  cyphal_bus: " << q(c.launch.cyphal_bus) << "\n";
  y << "dds:\n  domain_id: " << c.dds.domain_id << "\n  udp_config: " << q(c.dds.udp_config)
    << "\n  shm_config: " << q(c.dds.shm_config) << "\n  shared_memory: " << b(c.dds.shared_memory)
    << "\n  roudi_config: " << q(c.dds.roudi_config) << "\n"
    << "vio:\n  source: " << c.vio.source << "\n  rate_hz: " << n(c.vio.rate_hz) << "\n  position_noise_m: "
    << n(c.vio.position_noise_m) << "\n  velocity_noise_mps: " << n(c.vio.velocity_noise_mps) << "\n  seed: " << c.vio.seed
    << "\n  calibration: " << q(c.vio.calibration) << "\n";
  if (!c.vio.directory.empty()) y << "  directory: " << q(c.vio.directory) << "\n";
  y << "  device: " << q(c.vio.device) << "\n  estimator: " << c.vio.estimator << "\n"
    << "  window:\n    keyframes: " << c.vio.window.keyframes << "\n    max_iterations: " << c.vio.window.max_iterations
    << "\n    keyframe_interval: " << c.vio.window.keyframe_interval << "\n    marginalize: " << b(c.vio.window.marginalize)
    << "\n  relocalization:\n    max_s: " << n(c.vio.relocalization.max_s)
    << "\n    window_landmarks: " << b(c.vio.relocalization.window_landmarks)
     << "\n  gyro: " << b(c.vio.gyro) << "\n  imu: " << c.vio.imu << "\n  opencv_threads: " << c.vio.opencv_threads << "\n"
    << "sim:\n  camera_rate_hz: " << n(c.sim.camera_rate_hz) << "\n  image_noise_sigma: " << n(c.sim.image_noise_sigma)
    << "\n  disturbance_sigma_mps2: " << n(c.sim.disturbance_sigma_mps2) << "\n  seed: " << c.sim.seed
    << "\n  texture_seed: " << c.sim.texture_seed << "\n  setpoint_input: " << c.sim.setpoint_input
    << "\n  imu: " << b(c.sim.imu) << "\n"
    << "planner:\n  method: " << c.planner.method << "\n";
  if (!c.planner.planner_config.empty()) y << "  planner_config: " << q(c.planner.planner_config) << "\n";
  y << "  replan_period_s: " << n(c.planner.replan_period_s) << "\n  expected_latency_s: " << n(c.planner.expected_latency_s)
    << "\n  goal_tolerance_m: " << n(c.planner.goal_tolerance_m) << "\n  max_start_deviation_m: "
    << n(c.planner.max_start_deviation_m) << "\n"
    << "flight:\n  autopilot_link: " << c.flight.autopilot_link << "\n  link_timeout_s: " << n(c.flight.link_timeout_s)
    << "\n  estimator_timeout_s: " << n(c.flight.estimator_timeout_s) << "\n  planner_timeout_s: "
    << n(c.flight.planner_timeout_s) << "\n  estimator_land_after_s: " << n(c.flight.estimator_land_after_s) << "\n"
    << "setpoint:\n  rate_hz: " << n(c.setpoint.rate_hz) << "\n  max_trajectory_age_s: " << n(c.setpoint.max_trajectory_age_s)
    << "\n  max_odometry_age_s: " << n(c.setpoint.max_odometry_age_s) << "\n  max_jump_m: " << n(c.setpoint.max_jump_m)
    << "\n  rejoin_speed_mps: " << n(c.setpoint.rejoin_speed_mps)
    << "\n  max_rejoin_distance_m: " << n(c.setpoint.max_rejoin_distance_m)
    << "\n  hold_deceleration_mps2: " << n(c.setpoint.hold_deceleration_mps2)
    << "\n  link:\n    kind: " << c.setpoint.link.kind << "\n    status_rate_hz: " << n(c.setpoint.link.status_rate_hz)
    << "\n    cyphal:\n      interface: " << q(c.setpoint.link.cyphal.interface)
    << "\n      node_id: " << unsigned{c.setpoint.link.cyphal.node_id}
    << "\n      autopilot_node_id: " << unsigned{c.setpoint.link.cyphal.autopilot_node_id}
    << "\n      subject_id: " << c.setpoint.link.cyphal.subject_id << "\n      mtu: " << c.setpoint.link.cyphal.mtu
    << "\n    px4:\n      namespace: " << q(c.setpoint.link.px4.topic_namespace) << "\n      topic_suffix: "
    << q(c.setpoint.link.px4.topic_suffix) << "\n      offboard_rate_hz: " << n(c.setpoint.link.px4.offboard_rate_hz)
    << "\n      status_timeout_s: " << n(c.setpoint.link.px4.status_timeout_s) << "\n";
  return y.str();
}

}  // namespace apace::rt

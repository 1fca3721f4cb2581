#include "apace/app/plan_report.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "apace/scenario/scenario.hpp"

#ifndef APACE_SOURCE_DIR
#define APACE_SOURCE_DIR ""
#endif

namespace apace {

void write_plan_summary(JsonWriter& json, std::string_view planner, const PlanResult& result,
                        const PerceptionMetrics* perception, const ExactValidation* exact) {
  const PlanSummary& s = result.summary;
  json.field("status", result.ok() ? std::string_view("ok") : error_name(s.status));
  if (!s.message.empty()) json.field("message", s.message);
  json.key("warnings").begin_array();
  for (const auto& w : s.warnings) json.value(w);
  json.end_array();
  json.field("planner", planner);
  json.field("planning_time_s", s.planning_time_s);
  json.key("stage_times_s").begin_object();
  for (const auto& st : s.stages) json.field(st.name, st.time_s);
  json.end_object();
  json.key("iterations").begin_object();
  for (const auto& st : s.stages) json.field(st.name, st.iterations);
  json.end_object();
  json.key("stage_ended_by").begin_object();
  for (const auto& st : s.stages) json.field(st.name, st.ended_by);
  json.end_object();
  json.field("returned_stage", s.returned_stage);
  json.field("time_reallocations", s.time_reallocations);
  const TrajectoryMetrics& m = s.metrics;
  const bool t = result.has_trajectory;
  const double nan = std::nan("");
  json.field("length_m", t ? m.length_m : nan);
  json.field("duration_s", t ? m.duration_s : nan);
  json.field("min_clearance_m", t ? m.min_esdf_m : nan);  // the planner's ESDF
  json.field("min_clearance_certified_m", t ? m.min_clearance_m : nan);  // what its validation judged
  const bool e = t && exact != nullptr;
  json.field("min_clearance_exact_m", e ? exact->min_clearance_exact_m : nan);
  json.field("required_clearance_m", e ? exact->required_clearance_m : nan);  // the lowest asked anywhere
  json.field("min_clearance_margin_exact_m", e ? exact->min_clearance_margin_m : nan);  // < 0: violated
  if (e) {
    json.field("valid", result.ok() && exact->valid);
  } else {
    json.key("valid").null();
  }
  json.key("violations").begin_array();
  if (e) {
    for (const auto& v : exact->violations) json.value(v);
  }
  json.end_array();
  json.field("max_speed_mps", t ? m.max_speed_mps : nan);
  json.field("max_acc_mps2", t ? m.max_acc_mps2 : nan);
  json.field("max_yaw_rate_radps", t ? m.max_yaw_rate_radps : nan);
  // Exact-frustum figures between consecutive camera frames at the camera rate.
  const bool p = t && perception != nullptr;
  json.field("mean_covisible_features", p ? perception->mean_covisible_features : nan);
  if (p) {
    json.field("min_covisible_features", perception->min_covisible_features);
  } else {
    json.key("min_covisible_features").null();
  }
  json.field("max_parallax_deg", p ? perception->max_parallax_deg : nan);
  json.field("planning_features", s.planning_features);
  json.field("mean_pair_features", s.mean_pair_features);
  json.key("position_costs").begin_object();
  for (int i = 0; i < s.position_costs.count; ++i) json.field(s.position_costs.names[i], s.position_costs.values[i]);
  json.end_object();
}

std::string plan_summary_json(std::string_view planner, const PlanResult& result, const PerceptionMetrics* perception,
                              const ExactValidation* exact) {
  JsonWriter json;
  json.begin_object();
  write_plan_summary(json, planner, result, perception, exact);
  json.end_object();
  return json.str();
}

Status write_text_file(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) return make_error(ErrorCode::kIoError, "cannot write " + path);
  f << text;
  f.close();
  if (!f) return make_error(ErrorCode::kIoError, "write failed: " + path);
  return {};
}

Status write_trajectory_csv(const std::string& path, const Trajectory& traj, double rate_hz) {
  std::string out = "t_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,ax_mps2,ay_mps2,az_mps2,yaw_rad,yaw_rate_radps\n";
  const double duration = traj.duration_s();
  const int steps = static_cast<int>(std::floor(duration * rate_hz + 1e-9));
  char line[320];
  for (int i = 0; i <= steps + 1; ++i) {
    double t = i / rate_hz;
    if (i == steps + 1) {
      if (duration - steps / rate_hz < 1e-9) break;  // the end is already on the grid
      t = duration;
    }
    const Eigen::Vector3d p = traj.position.position(t), v = traj.position.velocity(t), a = traj.position.acceleration(t);
    const double yaw = traj.yaw.empty() ? 0.0 : traj.yaw.position(t)[0];
    const double rate = traj.yaw.empty() ? 0.0 : traj.yaw.velocity(t)[0];
    std::snprintf(line, sizeof line, "%.4f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.6f,%.6f\n", t, p.x(), p.y(),
                  p.z(), v.x(), v.y(), v.z(), a.x(), a.y(), a.z(), yaw, rate);
    out += line;
  }
  return write_text_file(path, out);
}

Status write_scene_json(const std::string& path, const Scenario& s) {
  JsonWriter json(1);
  const auto vec = [&](std::string_view k, const Eigen::Vector3d& v) {
    json.key(k).begin_array().value(v.x()).value(v.y()).value(v.z()).end_array();
  };
  json.begin_object();
  json.field("name", s.name);
  vec("world_min_m", s.world_min_m);
  vec("world_max_m", s.world_max_m);
  vec("start_m", s.start_position_m);
  vec("goal_m", s.goal_position_m);
  json.key("obstacles").begin_array();
  for (const auto& b : s.obstacles) {
    json.begin_object();
    json.field("name", b.name);
    vec("center_m", b.center_m);
    vec("size_m", b.size_m);
    json.field("yaw_rad", b.yaw_rad);
    json.field("texture", texture_name(b.texture));
    json.end_object();
  }
  json.end_array();
  json.key("features_m").begin_array();
  for (const auto& f : s.features) json.begin_array().value(f.x()).value(f.y()).value(f.z()).end_array();
  json.end_array();
  json.end_object();
  return write_text_file(path, json.str());
}

std::string find_plot_python() {
  // Debian's interpreter sees apt's python3-matplotlib; the first python3 on PATH may not.
  for (const char* candidate : {"/usr/bin/python3"}) {
    if (::access(candidate, X_OK) != 0) continue;
    const std::string cmd = std::string(candidate) + " -c 'import matplotlib' >/dev/null 2>&1";
    if (std::system(cmd.c_str()) == 0) return candidate;
  }
  return {};
}

namespace {
// An installed tree has the scripts in share/apace next to bin/; a build tree uses the source's.
std::string script_path(const std::string& name) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = exe.parent_path().parent_path() / "share" / "apace" / name;
    if (fs::exists(installed)) return installed.string();
  }
  return std::string(APACE_SOURCE_DIR) + "/scripts/" + name;
}
}  // namespace

Status run_plot_script(const std::string& script_name, const std::vector<std::string>& args) {
  const std::string python = find_plot_python();
  if (python.empty()) {
    return make_error(ErrorCode::kIoError,
                      "plot skipped: Debian's /usr/bin/python3 with python3-matplotlib not found (run scripts/install-deps)");
  }
  const std::string script = script_path(script_name);
  if (!std::filesystem::exists(script)) return make_error(ErrorCode::kIoError, "plot skipped: no plot script at " + script);
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(python.c_str()));
  argv.push_back(const_cast<char*>(script.c_str()));
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) return make_error(ErrorCode::kIoError, "plot skipped: fork failed");
  if (pid == 0) {
    ::execv(python.c_str(), argv.data());
    ::_exit(127);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return make_error(ErrorCode::kIoError, "plot skipped: waitpid failed");
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    return make_error(ErrorCode::kIoError,
                      script_name + " failed (exit " + std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) + ")");
  }
  return {};
}

Status render_plan_plot(const std::string& dir, const std::string& planner) {
  return run_plot_script("plot_plan.py", {dir, planner});
}

}  // namespace apace

#pragma once
// What apace-plan (and later tools) write about a plan: the summary JSON object, the
// 100 Hz trajectory CSV, the scene description the plot script reads, and the plot itself.
#include <string>
#include <vector>

#include "apace/app/json_writer.hpp"
#include "apace/planner/perception_metrics.hpp"
#include "apace/planner/planner.hpp"
#include "apace/validation/exact_validation.hpp"

namespace apace {

struct Scenario;

// Writes the summary's fields into an open JSON object.
// perception and exact may be null (no trajectory, no exact geometry); then their fields are
// null. `valid` is true only for an ok plan that passed the exact-geometry validation.
void write_plan_summary(JsonWriter& json, std::string_view planner, const PlanResult& result,
                        const PerceptionMetrics* perception, const ExactValidation* exact = nullptr);
std::string plan_summary_json(std::string_view planner, const PlanResult& result, const PerceptionMetrics* perception,
                              const ExactValidation* exact = nullptr);

// Header: t_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,ax_mps2,ay_mps2,az_mps2,yaw_rad,yaw_rate_radps
Status write_trajectory_csv(const std::string& path, const Trajectory& traj, double rate_hz = 100.0);
// World box, obstacles, features, start and goal, for plots.
Status write_scene_json(const std::string& path, const Scenario& scenario);
Status write_text_file(const std::string& path, const std::string& text);

// Debian's python3 (/usr/bin/python3) when it can import matplotlib; empty otherwise.
std::string find_plot_python();
// Runs scripts/NAME (installed: share/apace/NAME) with Debian's python3 and the arguments.
Status run_plot_script(const std::string& script_name, const std::vector<std::string>& args);
// Runs scripts/plot_plan.py on DIR (trajectory.csv, scene.json) writing DIR/plot.png.
Status render_plan_plot(const std::string& dir, const std::string& planner);

}  // namespace apace

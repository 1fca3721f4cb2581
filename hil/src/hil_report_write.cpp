// report.json, report.md, the plots and the terminal summary of a HIL run (hil_report.hpp).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "apace/hil/hil_plots.hpp"
#include "apace/hil/hil_report.hpp"

namespace apace::hil {
namespace {

std::string jnum(double v) {
  if (!std::isfinite(v)) return "null";
  char b[40];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}
// A drift figure, null when the flight was shorter than the segment.
std::string jrpe(const RelativePoseError& e) { return e.segments > 0 ? jnum(e.mean_fraction) : std::string("null"); }
std::string fmt(double v, const char* f = "%.3f") {
  if (!std::isfinite(v)) return "n/a";
  char b[40];
  std::snprintf(b, sizeof b, f, v);
  return b;
}
std::string jstats(const Stats& s) {
  return "{\"count\":" + std::to_string(s.count) + ",\"mean\":" + jnum(s.mean) + ",\"p50\":" + jnum(s.p50) +
         ",\"p99\":" + jnum(s.p99) + ",\"max\":" + jnum(s.max) + ",\"min\":" + jnum(s.min) + ",\"stddev\":" +
         jnum(s.stddev) + "}";
}
std::string jvec(const Eigen::Vector3d& v) { return "[" + jnum(v.x()) + "," + jnum(v.y()) + "," + jnum(v.z()) + "]"; }
std::string jstr(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\', o += c;
    else if (static_cast<unsigned char>(c) < 0x20) o += ' ';
    else o += c;
  }
  return o + "\"";
}
std::string ms(const Stats& s) {
  return fmt(s.p50 * 1e3, "%.1f") + " / " + fmt(s.p99 * 1e3, "%.1f") + " / " + fmt(s.max * 1e3, "%.1f") + " ms";
}

}  // namespace

Status write_hil_report(const HilReport& r, const std::string& dir, const std::string& run_json_members,
                        const std::string& title) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return make_error(ErrorCode::kIoError, "cannot create " + dir + ": " + ec.message());
  const std::filesystem::path d(dir);
  std::ostringstream j;
  j << "{\n  \"run\": {" << run_json_members << "},\n"
    << "  \"table1\": {\"fail\":" << (r.fail ? "true" : "false") << ",\"fail_reason\":" << jstr(r.fail_reason)
    << ",\"rmse_m\":" << jnum(r.rmse_m) << ",\"goal_error_m\":" << jnum(r.goal_error_m) << ",\"max_lost_s\":"
    << jnum(r.max_lost_s) << ",\"lost_s\":" << jnum(r.lost_s) << ",\"odometry\":" << r.odometry << ",\"matched\":"
    << r.matched << ",\"rpe_1m\":" << jrpe(r.rpe_1m) << ",\"rpe_5m\":" << jrpe(r.rpe_5m) << ",\"rpe_10m\":" << jrpe(r.rpe_10m)
    << "},\n"
    << "  \"goal\": {\"have_goal\":" << (r.have_goal ? "true" : "false") << ",\"goal_m\":" << jvec(r.goal_m)
    << ",\"final_true_m\":" << jvec(r.final_true_m) << ",\"final_true_to_goal_m\":" << jnum(r.final_true_to_goal_m)
    << ",\"reached\":" << (r.reached_goal ? "true" : "false") << ",\"flight_s\":" << jnum(r.flight_s) << "},\n"
    << "  \"plan_times_s\": " << jstats(r.plan_time_s) << ",\n"
    << "  \"plans\": {\"attempts\":" << r.plan_attempts << ",\"failures\":" << r.plan_failures
    << ",\"deadline_s\":" << jnum(r.deadline_s) << ",\"deadline_misses\":" << r.deadline_misses
    << ",\"planner_reported_deadline_misses\":" << r.planner_reported_deadline_misses
    << ",\"statuses_missing\":" << r.plan_statuses_missing << "},\n"
    << "  \"latency_s\": {\"definition\":" << jstr(kLatencyDefinition) << ",\"sensor_to_setpoint\":" << jstats(r.latency_s)
    << ",\"frame_to_odometry\":" << jstats(r.vo_latency_s) << ",\"plan_to_first_setpoint\":"
    << jstats(r.plan_to_setpoint_s) << "},\n"
    << "  \"setpoints\": {\"count\":" << r.setpoints << ",\"holding\":" << r.setpoints_holding << ",\"idle\":"
    << r.setpoints_idle << ",\"rate_hz\":" << jnum(r.setpoint_rate_hz) << ",\"nominal_rate_hz\":"
    << jnum(r.nominal_setpoint_rate_hz) << ",\"interval_s\":" << jstats(r.setpoint_interval_s)
    << ",\"jitter_s\":" << jnum(r.setpoint_interval_s.stddev) << ",\"jitter_p99_s\":" << jnum(r.setpoint_jitter_p99_s)
    << "},\n"
    << "  \"plots\": [\"trajectory_top.png\",\"estimator_error.png\",\"plan_times.png\",\"setpoint_intervals.png\"]\n}\n";
  {
    std::ofstream f(d / "report.json");
    f << j.str();
    if (!f) return make_error(ErrorCode::kIoError, "cannot write " + (d / "report.json").string());
  }
  std::ostringstream m;
  m << "# " << title << "\n\n"
    << "## Table I metrics\n\n| fail | RMSE | goal error | longest lost | true end to goal | reached |\n|---|---|---|---|---|---|\n"
    << "| " << (r.fail ? "yes (" + r.fail_reason + ")" : "no") << " | " << fmt(r.rmse_m) << " m | " << fmt(r.goal_error_m)
    << " m | " << fmt(r.max_lost_s, "%.2f") << " s | " << fmt(r.final_true_to_goal_m) << " m | "
    << (r.reached_goal ? "yes" : "no") << " |\n\n"
    << "Estimates: " << r.odometry << " (" << r.matched << " matched to the ground truth); flight "
    << fmt(r.flight_s, "%.1f") << " s. Rules as in the evaluation (hil/README.md): fail when the goal error exceeds 10 m "
    << "or the estimator is lost for more than 1 s in one stretch.\n\n"
    << "## Real time\n\n| figure | p50 / p99 / max |\n|---|---|\n"
    << "| plan time (" << r.plan_attempts << " plans, " << r.deadline_misses << " over the " << fmt(r.deadline_s, "%.2f")
    << " s deadline) | " << ms(r.plan_time_s) << " |\n"
    << "| sensor -> setpoint latency (" << r.latency_s.count << " plans) | " << ms(r.latency_s) << " |\n"
    << "| camera frame -> odometry received | " << ms(r.vo_latency_s) << " |\n"
    << "| plan done -> first setpoint of it | " << ms(r.plan_to_setpoint_s) << " |\n"
    << "| setpoint interval (" << fmt(r.setpoint_rate_hz, "%.1f") << " Hz, nominal " << fmt(r.nominal_setpoint_rate_hz, "%.0f")
    << " Hz; jitter " << fmt(r.setpoint_interval_s.stddev * 1e3, "%.3f") << " ms std, "
    << fmt(r.setpoint_jitter_p99_s * 1e3, "%.3f") << " ms p99 deviation) | " << ms(r.setpoint_interval_s) << " |\n\n"
    << "Deadline misses: " << r.deadline_misses << " (the planner's own count: " << r.planner_reported_deadline_misses
    << "); plan failures: " << r.plan_failures << "; setpoints: " << r.setpoints << " (" << r.setpoints_holding
    << " holding, " << r.setpoints_idle << " idle).\n\n"
    << "Sensor -> setpoint latency: " << kLatencyDefinition << "\n\n"
    << "![top view](trajectory_top.png)\n![estimator error](estimator_error.png)\n![plan times](plan_times.png)\n"
    << "![setpoint intervals](setpoint_intervals.png)\n";
  {
    std::ofstream f(d / "report.md");
    f << m.str();
    if (!f) return make_error(ErrorCode::kIoError, "cannot write " + (d / "report.md").string());
  }
  if (auto s = plot_trajectory_top(r, (d / "trajectory_top.png").string()); !s) return s;
  if (auto s = plot_estimator_error(r, (d / "estimator_error.png").string()); !s) return s;
  if (auto s = plot_histogram(r.plan_times, 1e3, r.deadline_s, "plan times", "plan time [ms]", "deadline",
                              (d / "plan_times.png").string());
      !s)
    return s;
  return plot_histogram(r.setpoint_intervals, 1e3, 1.0 / r.nominal_setpoint_rate_hz, "setpoint intervals",
                        "interval [ms]", "nominal period", (d / "setpoint_intervals.png").string());
}

std::string hil_report_text(const HilReport& r) {
  std::ostringstream o;
  o << "estimator: RMSE " << fmt(r.rmse_m) << " m, goal error " << fmt(r.goal_error_m) << " m, longest lost "
    << fmt(r.max_lost_s, "%.2f") << " s, fail " << (r.fail ? "yes (" + r.fail_reason + ")" : "no") << " (" << r.matched
    << " of " << r.odometry << " estimates matched)\n"
    << "vehicle: ended " << fmt(r.final_true_to_goal_m) << " m from the goal (" << (r.reached_goal ? "reached" : "not reached")
    << "), flight " << fmt(r.flight_s, "%.1f") << " s\n"
    << "plans: " << r.plan_attempts << ", time p50/p99/max " << ms(r.plan_time_s) << ", deadline misses "
    << r.deadline_misses << " (> " << fmt(r.deadline_s, "%.2f") << " s), failures " << r.plan_failures << "\n"
    << "sensor->setpoint latency p50/p99/max " << ms(r.latency_s) << " (" << r.latency_s.count << " plans)\n"
    << "setpoints: " << r.setpoints << " at " << fmt(r.setpoint_rate_hz, "%.1f") << " Hz, jitter "
    << fmt(r.setpoint_interval_s.stddev * 1e3, "%.3f") << " ms std, max interval " << fmt(r.setpoint_interval_s.max * 1e3, "%.1f")
    << " ms, holding " << r.setpoints_holding << "\n";
  return o.str();
}

}  // namespace apace::hil

#pragma once
// The report of one closed-loop HIL run (`apace-hil sim`) or log replay (`apace-hil replay`),
// computed from its MCAP log:
//   - Table I metrics (evaluation.hpp's rules): estimator RMSE of rt/apace/vio/odometry against
//     rt/apace/sim/ground_truth, goal error (estimate vs truth at the last matched sample), the
//     longest lost stretch, fail (goal error > 10 m or lost > 1 s); plus where the true vehicle
//     ended relative to the goal.
//   - Plan times from rt/apace/planner/status: every plan attempt once (the status whose `plans`
//     counter advanced, planning time > 0), p50/p99/max, misses of the deadline.
//   - Sensor -> setpoint latency per successful plan (definition in kLatencyDefinition).
//   - Setpoint rate and jitter from the rt/apace/setpoint header stamps.
// Matching an estimate to its truth: apace-sim stamps a pair and its ground truth with the
// same time, so the match is by equal stamp; after a re-stamping replay the pair's recorded
// camera frame (same stamp as the odometry) names the sim's frame sequence number, and the
// ground truth of the same sequence number is the truth.
#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "apace/core/error.hpp"
#include "apace/hil/relative_pose_error.hpp"

namespace apace::hil {

inline constexpr const char* kLatencyDefinition =
    "per successful plan: stamp of the first rt/apace/setpoint sampled from that plan (plan_id) minus the camera "
    "stamp of the newest rt/apace/vio/odometry received before the plan started (plan start = planner status stamp "
    "- planning_time_s; receive = the log's log_time on CLOCK_MONOTONIC). The planner polls odometry at 50 Hz, so "
    "it may have planned from an estimate up to 20 ms older: a lower bound by at most 20 ms.";

// What the report needs of a log, one entry per message (stamps CLOCK_MONOTONIC ns; receive
// times converted from the log's CLOCK_REALTIME log_time with the offset below).
struct LogOdometry {
  std::uint64_t stamp_ns = 0, receive_ns = 0, seq = 0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();
  std::uint8_t estimator_state = 0;  // rt::msg::EstimatorState
};
struct LogPlannerStatus {
  std::uint64_t stamp_ns = 0;
  std::uint32_t plan_id = 0, goal_id = 0;
  std::uint8_t last_status = 0;
  double planning_time_s = 0.0;
  std::uint64_t plans = 0, failures = 0, deadline_misses = 0;
};
struct LogSetpoint {
  std::uint64_t stamp_ns = 0, seq = 0;
  std::uint32_t plan_id = 0;
  std::uint8_t mode = 0;             // 0 tracking, 1 holding, 2 idle
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
};
struct LogFrame {
  std::uint64_t stamp_ns = 0, seq = 0;
};
struct HilLog {
  std::vector<LogOdometry> odometry, ground_truth;
  std::vector<LogPlannerStatus> planner_status;
  std::vector<LogSetpoint> setpoints;
  std::vector<LogFrame> camera_frames;
  std::optional<Eigen::Vector3d> goal_m;       // the last fly-to goal in the log
  std::int64_t realtime_minus_monotonic_ns = 0;  // log_time (CLOCK_REALTIME) -> CLOCK_MONOTONIC
};
// Reads the topics above from an MCAP log (apace-record's). The clock offset is the smallest
// publish_time - stamp over the setpoints (apace-setpoint stamps and writes in one iteration),
// else over the other topics.
Result<HilLog> read_hil_log(const std::string& mcap_path);

struct Stats {
  std::size_t count = 0;
  double mean = 0, p50 = 0, p99 = 0, max = 0, min = 0, stddev = 0;
};
// Nearest-rank percentiles (p50, p99), mean, population standard deviation; zeros when empty.
Stats stats_of(std::vector<double> values);

struct HilReportOptions {
  std::optional<Eigen::Vector3d> goal_m;  // default: the log's goal
  double deadline_s = 0.25;
  double setpoint_rate_hz = 100.0;        // nominal, for the jitter figures
  double fail_goal_error_m = 10.0;        // evaluation.hpp's rule
  double fail_lost_s = 1.0;
  double goal_tolerance_m = 0.5;          // reached: the true vehicle ended this close to the goal
};

struct ErrorSample {
  double t_s = 0;                          // since the first odometry
  Eigen::Vector3d p_est = Eigen::Vector3d::Zero(), p_true = Eigen::Vector3d::Zero();
  double error_m = 0;
  bool lost = false;
};

struct HilReport {
  // Table I
  std::size_t odometry = 0, matched = 0;
  double rmse_m = 0, goal_error_m = 0, max_lost_s = 0, lost_s = 0;
  // Drift over 1, 5 and 10 m of true path from positions only (the log's odometry records
  // carry no attitude here): the displacement error in the map frame over each segment.
  RelativePoseError rpe_1m, rpe_5m, rpe_10m;
  bool fail = false;
  std::string fail_reason;                 // goal_error | lost | no_match
  bool have_goal = false;
  Eigen::Vector3d goal_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d final_true_m = Eigen::Vector3d::Zero();
  double final_true_to_goal_m = 0;         // NaN without goal or truth
  bool reached_goal = false;
  double flight_s = 0;                      // first to last ground truth sample
  // plans
  std::size_t plan_attempts = 0, plan_failures = 0, plan_statuses_missing = 0;
  Stats plan_time_s;
  std::size_t deadline_misses = 0;          // planning_time_s > deadline_s
  std::uint64_t planner_reported_deadline_misses = 0;
  double deadline_s = 0.25;
  // latency
  Stats latency_s;                          // kLatencyDefinition
  Stats vo_latency_s;                       // odometry receive - its camera stamp
  Stats plan_to_setpoint_s;                 // first setpoint of a plan - the plan's status stamp
  // setpoints
  std::size_t setpoints = 0, setpoints_holding = 0, setpoints_idle = 0;
  double setpoint_rate_hz = 0, nominal_setpoint_rate_hz = 100;
  Stats setpoint_interval_s;                // stddev = the jitter
  double setpoint_jitter_p99_s = 0;         // p99 of |interval - nominal period|
  // series for the plots
  std::vector<ErrorSample> errors;
  std::vector<Eigen::Vector3d> truth_path, estimate_path, setpoint_path;
  std::vector<double> plan_times, setpoint_intervals;
};

HilReport analyze_hil_log(const HilLog& log, const HilReportOptions& options);

// DIR/report.json, DIR/report.md and the PNG plots (trajectory_top.png, estimator_error.png,
// plan_times.png, setpoint_intervals.png). `run` holds extra JSON members (already formatted
// "key":value pairs, may be empty) describing the run.
Status write_hil_report(const HilReport& report, const std::string& dir, const std::string& run_json_members,
                        const std::string& title);
// A few lines for the terminal.
std::string hil_report_text(const HilReport& report);

}  // namespace apace::hil

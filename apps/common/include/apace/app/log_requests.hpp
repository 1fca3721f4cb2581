#pragma once
// The planning requests of a logged flight (an MCAP log of apace-record), for apace-profile
// --log: at each time the planner planned (a PlannerStatus whose attempt counter moved, else
// each Trajectory, or N times evenly over the flight), the start state is the one apace-planner
// planned from (guidance::plan_start): the planner's current trajectory (the latest logged one
// published before the attempt) at t0 = the attempt's start + expected_latency_s (for an
// attempt that produced a trajectory, exactly that trajectory's start time), shifted to the
// odometry beyond max_start_deviation_m; the latest logged odometry (position, velocity, yaw;
// zero acceleration and yaw rate) when there is no trajectory yet or none was logged. Times are
// the messages' header stamps (the flight's clock), not the recorder's receive times. The goal
// is the latest logged fly-to goal (the scenario's goal when the log has none).
// Offline tooling: reads the whole log, allocates freely.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "apace/core/error.hpp"
#include "apace/planner/planner.hpp"

namespace apace {

enum class LogRequestTimes {
  kPlanner,  // PlannerStatus attempts, else Trajectory messages (an error when neither is logged)
  kEven,     // `even_count` times evenly between the first and the last odometry
};

struct LogRequestOptions {
  bool ground_truth = false;  // start states from rt/apace/sim/ground_truth instead of rt/apace/vio/odometry
  LogRequestTimes times = LogRequestTimes::kPlanner;
  int even_count = 100;
  // No request where the start is this close to the goal (apace-planner does not plan there;
  // planner.goal_tolerance_m of config/rt.yaml).
  double goal_tolerance_m = 0.2;
  // apace-planner's planner.expected_latency_s and planner.max_start_deviation_m (config/rt.yaml).
  double expected_latency_s = 0.1;
  double max_start_deviation_m = 0.5;
  // Always start from the odometry (zero acceleration), ignoring the logged trajectories: how
  // apace-profile rebuilt the requests before it followed guidance::plan_start; for comparison.
  bool odometry_start = false;
};

enum class StartSource {
  kTrajectory,  // the current trajectory's state at t0
  kRestart,     // that state shifted to the odometry (deviation beyond max_start_deviation_m)
  kOdometry,    // no current trajectory: the odometry
};
const char* start_source_name(StartSource s) noexcept;  // "trajectory" | "restart" | "odometry"

struct LogRequest {
  PlanRequest request;
  std::uint64_t log_time_ns = 0;  // of the planning time (receive clock of the recorder)
  std::uint32_t goal_id = 0;      // 0: the scenario's goal
  StartSource start_source = StartSource::kOdometry;
  double start_deviation_m = 0.0;  // odometry vs the current trajectory (0 without one)
  // The logged planner's outcome of this attempt (planner-status times only): its ErrorCode
  // (0 ok), or -1 when unknown (trajectory or even times).
  int logged_status = -1;
};

struct LogRequests {
  std::string path;
  std::string odometry_topic;
  std::string times;  // "planner_status", "trajectory" or "even"
  std::string goal;   // "log" or "scenario"
  std::uint64_t odometry_messages = 0;
  std::uint64_t rejected_odometry = 0;  // failed the receiver checks, or the estimator was not tracking
  std::uint64_t planning_times = 0;     // candidate times before the skips below
  std::uint64_t skipped_no_odometry = 0;
  std::uint64_t skipped_no_goal = 0;     // no fly-to goal yet, or the last goal was hold / land
  std::uint64_t skipped_at_goal = 0;
  std::uint64_t trajectory_messages = 0;
  std::uint64_t from_trajectory = 0, restarts = 0, from_odometry = 0;  // requests by StartSource
  double flight_s = 0.0;  // first to last odometry
  std::uint64_t first_odometry_log_ns = 0;
  std::vector<LogRequest> requests;
  std::vector<PlanRequest> plan_requests() const;
};

// Takes expected_latency_s, max_start_deviation_m and goal_tolerance_m from the flight's
// process config (the `planner:` section of config/rt.yaml); its loader's errors.
Status apply_process_config(const std::string& path, LogRequestOptions* options);

// Errors (each naming the file): the reader's (truncated or corrupt log, with the byte offset;
// `apace-log recover` makes a readable copy of a log cut off by a crash), no odometry on the
// chosen topic, an undecodable message, no planner messages for kPlanner, or no request left.
Result<LogRequests> log_plan_requests(const std::string& path, const Eigen::Vector3d& scenario_goal_m,
                                      const LogRequestOptions& options);

}  // namespace apace

#pragma once
// The planning requests of a logged flight (an MCAP log of apace-record), for apace-profile
// --log: at each time the planner planned (a PlannerStatus whose attempt counter moved, else
// each Trajectory, or N times evenly over the flight), the start state is the latest logged
// odometry (as apace-planner plans from the odometry: position, velocity, yaw; zero
// acceleration and yaw rate) and the goal the latest logged fly-to goal (the scenario's goal
// when the log has none). Offline tooling: reads the whole log, allocates freely.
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
};

struct LogRequest {
  PlanRequest request;
  std::uint64_t log_time_ns = 0;  // of the planning time (receive clock of the recorder)
  std::uint32_t goal_id = 0;      // 0: the scenario's goal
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
  double flight_s = 0.0;  // first to last odometry
  std::vector<LogRequest> requests;
  std::vector<PlanRequest> plan_requests() const;
};

// Errors (each naming the file): the reader's (truncated or corrupt log, with the byte offset;
// `apace-log recover` makes a readable copy of a log cut off by a crash), no odometry on the
// chosen topic, an undecodable message, no planner messages for kPlanner, or no request left.
Result<LogRequests> log_plan_requests(const std::string& path, const Eigen::Vector3d& scenario_goal_m,
                                      const LogRequestOptions& options);

}  // namespace apace

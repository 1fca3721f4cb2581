#pragma once
// apace-profile's measurements: repeated plans of one planner on one request, reduced to
// percentiles of wall time, CPU time and per-stage time and iterations, written as JSON and
// compared against a baseline JSON of the same shape.
#include <string>
#include <vector>

#include "apace/app/json_writer.hpp"
#include "apace/core/error.hpp"
#include "apace/planner/planner.hpp"

namespace apace {

struct Percentiles {
  double p50 = 0.0, p90 = 0.0, p99 = 0.0, max = 0.0, mean = 0.0;
};
// Nearest-rank percentiles; all zero for an empty input.
Percentiles percentiles(std::vector<double> values);

// This thread's CPU time in seconds.
double thread_cpu_s() noexcept;

struct StageSamples {
  std::string name;
  std::vector<double> time_ms;
  std::vector<double> iterations;
};

// A request the planner could not plan in the per-request check (profile_planner with
// check_requests): which one, the planner's status and message, and its start state.
struct FailedRequest {
  int request = 0;  // index into the request list
  std::string status, message;
  Eigen::Vector3d start_position_m = Eigen::Vector3d::Zero(), start_velocity_mps = Eigen::Vector3d::Zero(),
                  start_acceleration_mps2 = Eigen::Vector3d::Zero();
  double goal_distance_m = 0.0;
};

struct PlannerProfile {
  std::string planner;
  double deadline_s = 0.25;
  int failed = 0;             // plans without an ok status (and a trajectory)
  std::vector<std::pair<std::string, int>> failed_by_status;  // error_name -> count, first seen first
  int deadline_misses = 0;    // plans whose planning_time_s exceeded deadline_s
  std::vector<double> plan_ms;  // wall time per plan (the planner's planning_time_s)
  std::vector<double> cpu_ms;   // this thread's CPU time per plan
  std::vector<StageSamples> stages;
  double peak_rss_mb = 0.0;     // process peak resident set after this planner's plans
  // check_requests only: requests that failed their check plan (left out of the timed plans)
  // and how many requests the timed plans cycled through.
  bool checked = false;
  std::vector<FailedRequest> failed_requests;
  int timed_requests = 0;

  // Appends one plan's figures (stage order is the planner's own).
  void add(const PlanResult& result, double cpu_s);
};

// Runs `plans` plans and returns their profile. One warm-up plan first (not counted), as a
// planner process would do before it reports ready.
PlannerProfile profile_planner(Planner& planner, const PlanRequest& request, int plans, double deadline_s);
// The same over several requests (a logged flight's), cycling through them: plan i uses
// requests[i % size]; the warm-up plan uses requests[0]. An empty list gives an empty profile.
// With check_requests (a logged flight): first one untimed plan per request; the requests it
// cannot plan are listed in failed_requests with the planner's status, and the timed plans
// cycle through the others only (so failures of the request set never mix into the timing;
// `failed` then counts timed plans that failed although their check plan did not).
PlannerProfile profile_planner(Planner& planner, const std::vector<PlanRequest>& requests, int plans,
                               double deadline_s, bool check_requests = false);

struct MachineInfo {
  std::string arch, cpu_model;
  int cpus = 0;
};
MachineInfo machine_info();

// Where the requests came from: the scenario's start -> goal, or a log's planning requests.
struct ProfileSource {
  std::string kind = "scenario";  // "scenario" | "log"
  std::string path;               // the scenario or the log file
  int requests = 1;               // distinct requests the plans cycle through
  std::string odometry_topic, times, goal;  // log only (LogRequests' fields)
  double flight_s = 0.0;                    // log only
  std::vector<double> request_time_s;       // log only: each request's time since the first odometry
  std::vector<std::string> request_start;   // log only: each request's start source
  std::vector<int> request_logged_status;   // log only: the logged planner's ErrorCode, -1 unknown
};

void write_profile_json(JsonWriter& json, const MachineInfo& machine, const std::string& scenario,
                        const std::vector<PlannerProfile>& profiles);
void write_profile_json(JsonWriter& json, const MachineInfo& machine, const std::string& scenario,
                        const ProfileSource& source, const std::vector<PlannerProfile>& profiles);

// One line per planner and plan time per stage (for the histogram script): planner,stage,ms.
std::string profile_samples_csv(const std::vector<PlannerProfile>& profiles);

struct FigureComparison {
  std::string figure;  // e.g. "apace plan_time_ms.p99"
  double base = 0.0, current = 0.0, ratio = 0.0;
  bool judged = false;     // p50/p90/p99 plan time and p50 CPU time decide; max is noise on a VM
  bool regressed = false;  // judged and ratio > 1 + threshold
};
// Compares two profile JSON texts planner by planner (planners in only one are skipped).
// Errors: malformed JSON, or no planner in common.
Result<std::vector<FigureComparison>> compare_profiles(const std::string& base_json, const std::string& current_json,
                                                       double threshold);

}  // namespace apace

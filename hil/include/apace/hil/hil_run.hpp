#pragma once
// `apace-hil`: whole HIL runs of the flight software, recorded and reported.
//  - run_hil_sim: closed loop. A run config (DIR/run.yaml, from the base config with the
//    overrides) makes apace-launch start the Unix virtual CAN bus (apace-can bus), apace-sim as
//    world + simulated autopilot on that bus (sim.setpoint_input: cyphal), apace-vio on the
//    camera topic, apace-planner and apace-setpoint (setpoint.link.kind: cyphal); apace-record
//    writes DIR/run.mcap; apace-goal sends the scenario's goal; the run ends when the true
//    vehicle has been within goal_tolerance_m of the goal and slower than 0.2 m/s for
//    settle_s, at the timeout, or when a process dies. Everything is stopped by PID (SIGINT,
//    SIGKILL after a grace period) and the report (hil_report.hpp) is written into DIR.
//  - run_hil_replay: apace-launch with apace-vio (camera topic), apace-planner and
//    apace-setpoint, apace-record into DIR/replay.mcap, and apace-replay of the log's camera
//    frames, ground truth and goal; then the report of the new log.
// Exit status: 0 run completed (sim: goal reached) and nothing crashed, 1 failed (the reason
// is printed), 2 bad usage or input.
#include <cstdint>
#include <optional>
#include <string>

namespace apace::hil {

struct HilCommonOptions {
  std::string base_config;      // process config the run config starts from (config/rt-hil.yaml)
  std::string bin_dir;          // where apace-launch, apace-record, ... are
  std::string out_dir;          // run folder: run.yaml, *.mcap, logs/, report.*
  int domain = -1;              // DDS domain; -1: 1 + pid % 200
  bool shm = false;             // the flight processes over shared memory (apace-launch --shm)
  bool keep_schedule = false;   // apply the base config's schedule (SCHED_FIFO, mlockall)
  double timeout_s = 120.0;
};

struct HilSimOptions {
  HilCommonOptions common;
  std::string scenario;         // scenario YAML (start, goal, room)
  std::string planner = "apace";
  double vmax_mps = 0.0;        // 0: the scenario's limits.v_max_mps
  std::uint64_t seed = 1;       // sim.seed (disturbance, image noise)
  double goal_tolerance_m = 0.5;
  double settle_s = 0.5;
  // The operator model: the flight state machine ends a failsafe hold (estimator lost,
  // planner failure) only on a new command, so the goal is sent again once the estimator has
  // tracked for 1 s (at most max_resumes times; the count is in the report). Off: the first
  // failsafe hold ends the flight (timeout).
  bool resume_after_failsafe = true;
  int max_resumes = 5;
};

struct HilReplayOptions {
  HilCommonOptions common;
  std::string log_path;         // MCAP log with camera frames (and ground truth, goal)
  double rate = 1.0;
  bool as_fast_as_possible = false;
  // Lock-step replay (each frame processed before the next is published) is apace-replay's and
  // the processes' `--deterministic`; passed through unchanged when set.
  bool deterministic = false;
};

int run_hil_sim(const HilSimOptions& options);
int run_hil_replay(const HilReplayOptions& options);

}  // namespace apace::hil

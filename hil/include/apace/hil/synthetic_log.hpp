#pragma once
// A small synthetic flight log for deterministic replay tests (apace-log synth): odometry at
// a fixed rate on rt/apace/vio/odometry (source ground_truth, estimator tracking) starting at
// a scenario's start pose, hovering, then moving along the start heading with a speed ramp,
// and one fly-to goal (the scenario's) on rt/apace/goal. Every time in the file derives from
// fixed constants, so the same options give the same bytes.
#include <string>

#include "apace/core/error.hpp"
#include "apace/hil/mcap_records.hpp"

namespace apace::hil {

struct SyntheticLogOptions {
  std::string scenario_path;
  std::string out_path;
  double duration_s = 4.0;
  double odometry_rate_hz = 50.0;
  double goal_time_s = 0.2;       // when the goal is logged
  double move_time_s = 0.5;       // odometry starts moving (1 s ramp to speed_mps)
  double speed_mps = 0.5;
  mcap::Compression compression = mcap::Compression::kZstd;
};

struct SyntheticLogReport {
  std::uint64_t messages = 0;
};

Result<SyntheticLogReport> write_synthetic_log(const SyntheticLogOptions& options);

}  // namespace apace::hil

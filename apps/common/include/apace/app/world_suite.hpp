#pragma once
// The world suite: generated worlds of several families (modules/worlds), each planned by
// each planner twice, once on iteration budgets only (reproducible on any machine and load)
// and once under the deadline; every plan judged on the exact geometry. Rows, per-family and
// overall figures, and the failures, as JSON, a Markdown table and a CSV.
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "apace/app/profile.hpp"
#include "apace/core/error.hpp"
#include "apace/planner/planner.hpp"
#include "apace/worlds/world_generator.hpp"

namespace apace {

struct SuiteOptions {
  std::vector<WorldFamily> families;
  int worlds_per_family = 3;
  std::uint64_t seed = 1;                 // world i of a family has seed + i
  std::vector<std::string> planners{"pag", "apace"};
  std::vector<std::string> modes{"budgets", "deadline"};  // "budgets": iteration_budgets_only
  PlannerConfig config;                   // the one parameter set for every world
  WorldGenConfig generator;
  std::string worlds_dir;                 // where each world's file is written; empty: not written
  int jobs = 1;                           // worlds planned at once (timings are then under load)
};

struct SuiteRow {
  std::string family, world_file, mode, planner;
  std::uint64_t seed = 0;
  std::string status = "ok";              // the planner's status name, "ok" when it planned
  std::string message;
  bool planned = false;                   // the planner returned ok
  bool valid = false;                     // planned and valid on the exact geometry
  std::vector<std::string> violations;    // exact-geometry validation
  std::vector<std::string> warning_kinds;
  double plan_ms = 0.0, cpu_ms = 0.0;
  std::vector<std::pair<std::string, double>> stage_ms;
  double min_clearance_esdf_m = 0.0, min_clearance_exact_m = 0.0, length_m = 0.0, duration_s = 0.0;
  double mean_covisible = 0.0, max_parallax_deg = 0.0;
  int min_covisible = 0;
  bool deadline_miss = false;
  // The world's draw.
  double v_max_mps = 0.0, density_per_m2 = 0.0;
  int features = 0;
  bool mid_flight = false;
};

// Plans every world; `progress` (may be empty) gets one line per world. Errors: a world that
// cannot be generated, a planner that cannot be made, a world file that cannot be written.
Result<std::vector<SuiteRow>> run_world_suite(const SuiteOptions& options,
                                              const std::function<void(const std::string&)>& progress = {});

// "valid", "invalid_exact" (ok on the planner's map, invalid on the exact geometry) or the
// planner's status.
std::string suite_outcome(const SuiteRow& row);

// One group of rows: a mode, a planner and a family ("all" for every family).
struct SuiteGroup {
  std::string mode, planner, family;
  int worlds = 0, planned = 0, valid = 0, deadline_misses = 0;
  std::vector<std::pair<std::string, int>> outcomes;   // "valid", "invalid_exact", or the planner's status
  std::vector<std::pair<std::string, int>> fallbacks;  // warning kind -> plans with it
  Percentiles plan_ms, cpu_ms;
  std::vector<std::pair<std::string, Percentiles>> stage_ms;
  double time_ratio_to_pag_p50 = 0.0;    // median over worlds of plan time / PAG's (0: no PAG)
  double length_ratio_to_pag_p50 = 0.0;  // median over worlds both planned of length / PAG's
  int covisible_min = 0;                 // over planned rows
  double covisible_mean = 0.0;           // mean over planned rows of their mean
  double max_parallax_deg = 0.0;
};

std::vector<SuiteGroup> summarize_suite(const std::vector<SuiteRow>& rows, const SuiteOptions& options);

std::string suite_json(const std::vector<SuiteRow>& rows, const std::vector<SuiteGroup>& groups,
                       const SuiteOptions& options, const MachineInfo& machine);
std::string suite_table_md(const std::vector<SuiteRow>& rows, const std::vector<SuiteGroup>& groups,
                           const SuiteOptions& options, const MachineInfo& machine);
std::string suite_rows_csv(const std::vector<SuiteRow>& rows);

}  // namespace apace

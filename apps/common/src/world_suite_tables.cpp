// The suite's human-readable table (Markdown) and its per-row CSV.
#include <sstream>

#include "apace/app/world_suite.hpp"

namespace apace {
namespace {

std::string fixed(double v, int digits) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(digits);
  os << v;
  return os.str();
}

std::string join_counts(const std::vector<std::pair<std::string, int>>& counts) {
  std::string s;
  for (const auto& [k, n] : counts) s += (s.empty() ? "" : ", ") + k + " " + std::to_string(n);
  return s.empty() ? "–" : s;
}

void table_for_mode(std::ostringstream& os, const std::vector<SuiteGroup>& groups, const std::string& mode) {
  os << "\n## " << (mode == "budgets" ? "Iteration budgets only (reproducible)" : "Under the deadline") << "\n\n";
  os << "| family | planner | worlds | valid | outcomes | fallbacks | deadline misses | plan ms p50 / p90 / p99 / max "
        "| CPU ms p50 | time / PAG p50 | covisible min / mean | max parallax deg | length / PAG p50 |\n";
  os << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const SuiteGroup& g : groups) {
    if (g.mode != mode) continue;
    const double rate = g.worlds > 0 ? 100.0 * g.valid / g.worlds : 0.0;
    os << "| " << (g.family == "all" ? "**all**" : g.family) << " | " << g.planner << " | " << g.worlds << " | "
       << g.valid << " (" << fixed(rate, 1) << " %) | " << join_counts(g.outcomes) << " | " << join_counts(g.fallbacks)
       << " | " << g.deadline_misses << " | " << fixed(g.plan_ms.p50, 1) << " / " << fixed(g.plan_ms.p90, 1) << " / "
       << fixed(g.plan_ms.p99, 1) << " / " << fixed(g.plan_ms.max, 1) << " | " << fixed(g.cpu_ms.p50, 1) << " | "
       << (g.planner == "pag" ? "–" : fixed(g.time_ratio_to_pag_p50, 2)) << " | " << g.covisible_min << " / "
       << fixed(g.covisible_mean, 1) << " | " << fixed(g.max_parallax_deg, 1) << " | "
       << (g.planner == "pag" ? "–" : fixed(g.length_ratio_to_pag_p50, 3)) << " |\n";
  }
}

}  // namespace

std::string suite_table_md(const std::vector<SuiteRow>& rows, const std::vector<SuiteGroup>& groups,
                           const SuiteOptions& o, const MachineInfo& machine) {
  std::ostringstream os;
  os << "# World suite\n\n";
  os << "Machine: " << machine.cpu_model << " (" << machine.arch << ", " << machine.cpus << " CPUs); " << o.jobs
     << " world(s) at once. Seed " << o.seed << ", " << o.worlds_per_family << " worlds per family; deadline "
     << o.config.deadline_s << " s; validity on the exact geometry at " << o.config.validation.min_clearance_m
     << " m clearance and the vehicle's limits.\n";
  os << "\"valid\" = the planner returned ok and the plan passed the exact-geometry validation; \"invalid_exact\" = ok "
        "but not valid there. Covisible features: exact frustum, consecutive frames at the camera rate, over planned "
        "plans.\n";
  for (const std::string& mode : o.modes) table_for_mode(os, groups, mode);
  os << "\n## Failures (every plan that is not valid)\n\n";
  int n = 0;
  for (const SuiteRow& r : rows) {
    if (r.valid) continue;
    ++n;
    os << "- " << r.mode << " " << r.planner << " `" << r.world_file << "` (family " << r.family << ", seed " << r.seed
       << "): " << suite_outcome(r);
    if (!r.message.empty()) os << ": " << r.message;
    for (const auto& v : r.violations) os << "; " << v;
    os << "\n";
  }
  if (n == 0) os << "None.\n";
  return os.str();
}

std::string suite_rows_csv(const std::vector<SuiteRow>& rows) {
  std::ostringstream os;
  os.precision(6);
  os << "mode,planner,family,seed,outcome,plan_ms,cpu_ms,min_clearance_m,min_clearance_exact_m,length_m,"
        "mean_covisible,min_covisible,max_parallax_deg,v_max_mps,density_per_m2,features,mid_flight\n";
  for (const SuiteRow& r : rows) {
    os << r.mode << "," << r.planner << "," << r.family << "," << r.seed << "," << suite_outcome(r) << "," << r.plan_ms << ","
       << r.cpu_ms << "," << r.min_clearance_esdf_m << "," << r.min_clearance_exact_m << "," << r.length_m << ","
       << r.mean_covisible << "," << r.min_covisible << "," << r.max_parallax_deg << "," << r.v_max_mps << ","
       << r.density_per_m2 << "," << r.features << "," << (r.mid_flight ? 1 : 0) << "\n";
  }
  return os.str();
}

}  // namespace apace

// The suite's reductions (groups per mode, planner and family) and its JSON.
#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "apace/app/json_writer.hpp"
#include "apace/app/world_suite.hpp"

namespace apace {
namespace {

void count(std::vector<std::pair<std::string, int>>& counts, const std::string& key) {
  auto it = std::find_if(counts.begin(), counts.end(), [&](const auto& c) { return c.first == key; });
  if (it == counts.end()) {
    counts.emplace_back(key, 1);
  } else {
    ++it->second;
  }
}


double median(std::vector<double> v) { return v.empty() ? 0.0 : percentiles(std::move(v)).p50; }

const SuiteRow* pag_row(const std::vector<SuiteRow>& rows, const SuiteRow& r) {
  for (const SuiteRow& x : rows) {
    if (x.planner == "pag" && x.mode == r.mode && x.seed == r.seed && x.family == r.family) return &x;
  }
  return nullptr;
}

SuiteGroup summarize_group(const std::vector<SuiteRow>& all, const std::vector<const SuiteRow*>& rows) {
  SuiteGroup g;
  std::vector<double> plan, cpu, time_ratio, length_ratio;
  std::vector<std::pair<std::string, std::vector<double>>> stages;
  g.covisible_min = std::numeric_limits<int>::max();
  for (const SuiteRow* r : rows) {
    ++g.worlds;
    g.planned += r->planned ? 1 : 0;
    g.valid += r->valid ? 1 : 0;
    g.deadline_misses += r->deadline_miss ? 1 : 0;
    count(g.outcomes, suite_outcome(*r));
    std::vector<std::string> kinds = r->warning_kinds;
    std::sort(kinds.begin(), kinds.end());
    kinds.erase(std::unique(kinds.begin(), kinds.end()), kinds.end());
    for (const auto& k : kinds) count(g.fallbacks, k);
    plan.push_back(r->plan_ms);
    cpu.push_back(r->cpu_ms);
    for (const auto& [name, ms] : r->stage_ms) {
      auto it = std::find_if(stages.begin(), stages.end(), [&](const auto& s) { return s.first == name; });
      if (it == stages.end()) it = stages.insert(stages.end(), {name, {}});
      it->second.push_back(ms);
    }
    if (const SuiteRow* pag = pag_row(all, *r); pag != nullptr && pag->plan_ms > 0.0) {
      time_ratio.push_back(r->plan_ms / pag->plan_ms);
      if (r->planned && pag->planned && pag->length_m > 0.0) length_ratio.push_back(r->length_m / pag->length_m);
    }
    if (r->planned) {
      g.covisible_min = std::min(g.covisible_min, r->min_covisible);
      g.covisible_mean += r->mean_covisible;
      g.max_parallax_deg = std::max(g.max_parallax_deg, r->max_parallax_deg);
    }
  }
  if (g.planned > 0) g.covisible_mean /= g.planned;
  if (g.planned == 0) g.covisible_min = 0;
  g.plan_ms = percentiles(plan);
  g.cpu_ms = percentiles(cpu);
  for (auto& [name, v] : stages) g.stage_ms.emplace_back(name, percentiles(v));
  g.time_ratio_to_pag_p50 = median(time_ratio);
  g.length_ratio_to_pag_p50 = median(length_ratio);
  return g;
}

void write_counts(JsonWriter& json, std::string_view key, const std::vector<std::pair<std::string, int>>& counts) {
  json.key(key).begin_object();
  for (const auto& [k, n] : counts) json.field(k, n);
  json.end_object();
}

void write_pct(JsonWriter& json, std::string_view key, const Percentiles& p) {
  json.key(key).begin_object();
  json.field("p50", p.p50).field("p90", p.p90).field("p99", p.p99).field("max", p.max).field("mean", p.mean);
  json.end_object();
}

void write_group(JsonWriter& json, const SuiteGroup& g) {
  json.begin_object();
  json.field("mode", g.mode).field("planner", g.planner).field("family", g.family);
  json.field("worlds", g.worlds).field("planned", g.planned).field("valid", g.valid);
  json.field("valid_rate", g.worlds > 0 ? static_cast<double>(g.valid) / g.worlds : 0.0);
  json.field("deadline_misses", g.deadline_misses);
  write_counts(json, "outcomes", g.outcomes);
  write_counts(json, "fallbacks", g.fallbacks);
  write_pct(json, "plan_time_ms", g.plan_ms);
  write_pct(json, "cpu_time_ms", g.cpu_ms);
  json.key("stage_time_ms").begin_object();
  for (const auto& [name, p] : g.stage_ms) write_pct(json, name, p);
  json.end_object();
  json.field("time_ratio_to_pag_p50", g.time_ratio_to_pag_p50);
  json.field("length_ratio_to_pag_p50", g.length_ratio_to_pag_p50);
  json.field("covisible_min", g.covisible_min).field("covisible_mean", g.covisible_mean);
  json.field("max_parallax_deg", g.max_parallax_deg);
  json.end_object();
}

void write_row(JsonWriter& json, const SuiteRow& r) {
  json.begin_object();
  json.field("family", r.family).field("seed", static_cast<long long>(r.seed)).field("world_file", r.world_file);
  json.field("mode", r.mode).field("planner", r.planner).field("outcome", suite_outcome(r)).field("status", r.status);
  if (!r.message.empty()) json.field("message", r.message);
  json.key("violations").begin_array();
  for (const auto& v : r.violations) json.value(v);
  json.end_array();
  json.key("warning_kinds").begin_array();
  for (const auto& w : r.warning_kinds) json.value(w);
  json.end_array();
  json.field("plan_time_ms", r.plan_ms).field("cpu_time_ms", r.cpu_ms).field("deadline_miss", r.deadline_miss);
  json.key("stage_time_ms").begin_object();
  for (const auto& [name, ms] : r.stage_ms) json.field(name, ms);
  json.end_object();
  json.field("min_clearance_m", r.min_clearance_esdf_m).field("min_clearance_exact_m", r.min_clearance_exact_m);
  json.field("length_m", r.length_m).field("duration_s", r.duration_s);
  json.field("mean_covisible_features", r.mean_covisible).field("min_covisible_features", r.min_covisible);
  json.field("max_parallax_deg", r.max_parallax_deg);
  json.field("v_max_mps", r.v_max_mps).field("density_per_m2", r.density_per_m2).field("features", r.features);
  json.field("mid_flight", r.mid_flight);
  json.end_object();
}

}  // namespace

std::string suite_outcome(const SuiteRow& r) { return r.valid ? "valid" : r.planned ? "invalid_exact" : r.status; }

std::vector<SuiteGroup> summarize_suite(const std::vector<SuiteRow>& rows, const SuiteOptions& o) {
  std::vector<SuiteGroup> groups;
  std::vector<std::string> families{"all"};
  for (const WorldFamily f : o.families) families.emplace_back(family_name(f));
  for (const std::string& mode : o.modes) {
    for (const std::string& planner : o.planners) {
      for (const std::string& family : families) {
        std::vector<const SuiteRow*> sel;
        for (const SuiteRow& r : rows) {
          if (r.mode == mode && r.planner == planner && (family == "all" || r.family == family)) sel.push_back(&r);
        }
        SuiteGroup g = summarize_group(rows, sel);
        g.mode = mode;
        g.planner = planner;
        g.family = family;
        groups.push_back(std::move(g));
      }
    }
  }
  return groups;
}

std::string suite_json(const std::vector<SuiteRow>& rows, const std::vector<SuiteGroup>& groups, const SuiteOptions& o,
                       const MachineInfo& machine) {
  JsonWriter json;
  json.begin_object();
  json.key("machine").begin_object();
  json.field("arch", machine.arch).field("cpu_model", machine.cpu_model).field("cpus", machine.cpus);
  json.end_object();
  json.field("seed", static_cast<long long>(o.seed)).field("worlds_per_family", o.worlds_per_family);
  json.field("jobs", o.jobs).field("deadline_s", o.config.deadline_s);
  json.field("validation_clearance_m", o.config.validation.min_clearance_m);
  json.key("groups").begin_array();
  for (const SuiteGroup& g : groups) write_group(json, g);
  json.end_array();
  json.key("failures").begin_array();
  for (const SuiteRow& r : rows) {
    if (!r.valid) write_row(json, r);
  }
  json.end_array();
  json.key("rows").begin_array();
  for (const SuiteRow& r : rows) write_row(json, r);
  json.end_array();
  json.end_object();
  return json.str();
}

}  // namespace apace

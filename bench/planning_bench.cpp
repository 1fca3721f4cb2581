// Planning benchmarks on the shipped paper_room scenario (not part of the test suite):
//   build/bin/apace-bench [--benchmark_repetitions=N ...]
// Targets and measured figures live in docs/PERFORMANCE.md.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <iostream>
#include <vector>

#include "apace/frontend/astar.hpp"
#include "apace/frontend/initial_trajectory.hpp"
#include "apace/planner/planner.hpp"
#include "apace/position_opt/position_optimizer.hpp"
#include "apace/scenario/scenario.hpp"

namespace {

using namespace apace;

const Scenario& paper_room() {
  static const Scenario s = [] {
    auto loaded = load_scenario(std::string(APACE_SOURCE_DIR) + "/scenarios/paper_room.yaml");
    if (!loaded) {
      std::cerr << loaded.error().message << "\n";
      std::exit(2);
    }
    return *loaded;
  }();
  return s;
}


const PlanningWorld& world() {
  static const PlanningWorld w = *build_world(paper_room());
  return w;
}

void BM_EsdfBuild(benchmark::State& state) {
  const Scenario& s = paper_room();
  OccupancyGrid grid(s.world_min_m, s.world_max_m, s.resolution_m);
  for (const auto& b : s.obstacles) grid.add_box(b.center_m, b.size_m, b.yaw_rad);
  for (auto _ : state) {
    Esdf esdf(grid);
    benchmark::DoNotOptimize(esdf.voxel_distance(Eigen::Vector3i(1, 1, 1)));
  }
  state.counters["voxels"] = static_cast<double>(grid.num_voxels());
}
BENCHMARK(BM_EsdfBuild)->Unit(benchmark::kMillisecond);

void BM_AStar(benchmark::State& state) {
  const Scenario& s = paper_room();
  AStarSearch astar;
  astar.configure(world().esdf, PlannerConfig{}.frontend.astar);
  std::vector<Eigen::Vector3d> path;
  path.reserve(4096);
  AStarStats stats;
  for (auto _ : state) {
    auto ok = astar.search(s.start_position_m, s.goal_position_m, &path, &stats);
    benchmark::DoNotOptimize(ok);
  }
  state.counters["expansions"] = static_cast<double>(stats.expansions);
}
BENCHMARK(BM_AStar)->Unit(benchmark::kMillisecond);

void BM_PositionOptimization(benchmark::State& state) {
  const Scenario& s = paper_room();
  const PlannerConfig config;
  AStarSearch astar;
  astar.configure(world().esdf, config.frontend.astar);
  std::vector<Eigen::Vector3d> path;
  if (!astar.search(s.start_position_m, s.goal_position_m, &path)) {
    state.SkipWithError("no path");
    return;
  }
  path = shortcut_path(path, world().esdf, config.frontend.astar.clearance_m);
  StartState start;
  start.position_m = s.start_position_m;
  auto initial = initial_trajectory(path, start, s.v_max_mps, s.a_max_mps2, config.frontend.initial);
  SmoothnessCost smooth;
  CollisionCost collision(&world().esdf, config.position.clearance_m, config.position.samples_per_segment);
  FeasibilityCost feas(0.95 * s.v_max_mps, 0.95 * s.a_max_mps2);
  PositionOptimizer opt;
  (void)opt.configure(config.frontend.initial.max_control_points);
  (void)opt.add_term(&smooth, config.position.w_smooth);
  (void)opt.add_term(&collision, config.position.w_collision);
  (void)opt.add_term(&feas, config.position.w_feasibility);
  MinimizerBudget budget = config.position.budget;
  budget.max_time_s = 0.0;  // iteration budget only: what is measured is the work
  int evals = 0;
  for (auto _ : state) {
    Eigen::Matrix3Xd ctrl = initial->control_points();
    evals = opt.optimize(ctrl, initial->dt(), budget).evaluations;
    benchmark::DoNotOptimize(ctrl.data());
  }
  state.counters["evaluations"] = evals;
  state.counters["control_points"] = static_cast<double>(initial->num_control_points());
}
BENCHMARK(BM_PositionOptimization)->Unit(benchmark::kMillisecond);

// Per-plan wall times (the planner's own planning_time_s) -> median, p99 and max counters.
class PlanTimes {
 public:
  PlanTimes() { ms_.reserve(4096); }
  void add(double seconds) { ms_.push_back(seconds * 1e3); }
  void report(benchmark::State& state) {
    if (ms_.empty()) return;
    std::sort(ms_.begin(), ms_.end());
    const auto at = [&](double q) { return ms_[static_cast<size_t>(q * static_cast<double>(ms_.size() - 1))]; };
    state.counters["median_ms"] = at(0.5);
    state.counters["p99_ms"] = at(0.99);
    state.counters["max_ms"] = ms_.back();
    state.counters["plans"] = static_cast<double>(ms_.size());
  }

 private:
  std::vector<double> ms_;
};

void BM_PlanPaperRoom(benchmark::State& state, const char* planner_name) {
  const Scenario& s = paper_room();
  auto planner = make_planner(planner_name, world(), PlannerConfig{});
  if (!planner) {
    state.SkipWithError(planner.error().message.c_str());
    return;
  }
  const PlanRequest req = scenario_request(s);
  PlanTimes times;
  for (auto _ : state) {
    PlanResult r = (*planner)->plan(req);
    if (!r.ok()) state.SkipWithError("plan failed");
    times.add(r.summary.planning_time_s);
    benchmark::DoNotOptimize(r.trajectory.position.control_points().data());
  }
  times.report(state);
}
BENCHMARK_CAPTURE(BM_PlanPaperRoom, pag, "pag")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanPaperRoom, apace, "apace")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanPaperRoom, paw, "paw")->Unit(benchmark::kMillisecond)->Iterations(2);

// APACE with ten times the feature density of paper_room (the cloud is re-sampled), 1000
// plans: max_ms is the worst plan of the run and deadline_misses counts plans over 250 ms.
void BM_PlanPaperRoom10xDensity(benchmark::State& state) {
  static const PlanningWorld dense = [] {
    Scenario s = paper_room();
    s.feature_density_per_m2 *= 10.0;
    s.features = sample_surface_features(s);
    return *build_world(s);
  }();
  const Scenario& s = paper_room();
  auto planner = make_planner("apace", dense, PlannerConfig{});
  if (!planner) {
    state.SkipWithError(planner.error().message.c_str());
    return;
  }
  const PlanRequest req = scenario_request(s);
  PlanTimes times;
  int misses = 0;
  for (auto _ : state) {
    PlanResult r = (*planner)->plan(req);
    if (!r.ok()) state.SkipWithError("plan failed");
    times.add(r.summary.planning_time_s);
    misses += r.summary.planning_time_s > 0.25;
  }
  times.report(state);
  state.counters["deadline_misses"] = misses;
  state.counters["features"] = static_cast<double>(dense.features_m.size());
}
BENCHMARK(BM_PlanPaperRoom10xDensity)->Unit(benchmark::kMillisecond)->Iterations(1000);

}  // namespace

BENCHMARK_MAIN();

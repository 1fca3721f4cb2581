#pragma once
// Grid A* over voxel centres, 26-connected, step cost = Euclidean length, heuristic = the
// exact free-space cost of the 26-connected grid ("octile"; or Euclidean distance): both are
// admissible and consistent, so with heuristic_weight = 1 the path is optimal on the graph.
// A weight w > 1 (weighted A*) returns a path at most w times the optimum and expands far
// fewer voxels; shortcutting and stage 1 then straighten it.
// A voxel is traversable when its ESDF distance is >= clearance_m. Start and goal snap to
// their voxel centres; the returned path begins at the exact start and ends at the exact goal.
// configure() sizes every buffer for the grid; search() then allocates nothing beyond the
// output vector's growth (reserve it) and is bounded by max_expansions.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "apace/core/error.hpp"
#include "apace/map/clearance_requirement.hpp"
#include "apace/map/esdf.hpp"

namespace apace {

struct AStarConfig {
  double clearance_m = 0.3;          // voxels closer than this to obstacles are blocked
  std::int64_t max_expansions = 2'000'000;  // budget; exceeded -> kUnreachable with a message
  // Added option: use the exact free-space 26-connected ("octile") distance instead of the
  // Euclidean one. Also admissible and consistent, so the path cost is the same optimum, but
  // it expands far fewer voxels in open rooms (measured ~40x on a 22 x 12 x 4 m room).
  bool octile_heuristic = true;
  double heuristic_weight = 1.0;     // >= 1; path cost <= weight x optimum (the planner uses 1.2)
};

struct AStarStats {
  std::int64_t expansions = 0;
  double path_length_m = 0.0;
};

class AStarSearch {
 public:
  void configure(const Esdf& esdf, const AStarConfig& config);  // keeps a pointer to esdf
  // Relaxes the clearance near the requirement's start and goal until the next relax(): a
  // voxel becomes traversable where its ESDF distance is >= requirement.at(its centre), and
  // the start and goal checks ask requirement.at() (config.clearance_m is the requirement's
  // clearance_m elsewhere). relax(everywhere(clearance)) undoes it. Allocates nothing after
  // configure().
  void relax(const ClearanceRequirement& requirement) noexcept;
  // Errors: kStartInCollision / kGoalInCollision (outside the world or closer than the
  // clearance), kUnreachable (no path, or the expansion budget ran out), kNotConfigured.
  // max_time_s > 0 bounds the search's wall time (checked every 256 expansions):
  // kDeadlineExceeded when it runs out.
  Status search(const Eigen::Vector3d& start_m, const Eigen::Vector3d& goal_m,
                std::vector<Eigen::Vector3d>* path, AStarStats* stats = nullptr, double max_time_s = 0.0);

 private:
  const Esdf* esdf_ = nullptr;
  AStarConfig config_;
  std::vector<float> g_;              // cost-to-come per voxel
  std::vector<std::int32_t> parent_;  // parent voxel (linear), -1 none
  std::vector<std::uint32_t> epoch_;  // search id that last touched each voxel
  std::uint32_t current_epoch_ = 0;
  struct HeapEntry { float f; std::int32_t voxel; };
  std::vector<HeapEntry> heap_;
  // Added by the implementation: traversability per voxel (ESDF >= clearance), computed in
  // configure(), and the 26 neighbour steps.
  std::vector<std::uint8_t> traversable_;
  std::vector<std::int32_t> opened_;  // voxels made traversable by relax(), to undo
  ClearanceRequirement requirement_;
  struct Step { int dx, dy, dz; std::int32_t dlin; float cost; };
  Step steps_[26] = {};
  Eigen::Vector3i size_ = Eigen::Vector3i::Zero();
};

// Removes intermediate waypoints while the straight segment between the kept ones stays at
// least the required clearance from obstacles (checked at steps of half a voxel). Keeps the
// end points.
std::vector<Eigen::Vector3d> shortcut_path(const std::vector<Eigen::Vector3d>& path, const Esdf& esdf,
                                           const ClearanceRequirement& requirement);
std::vector<Eigen::Vector3d> shortcut_path(const std::vector<Eigen::Vector3d>& path,
                                           const Esdf& esdf, double clearance_m);

// True when every point q of the segment a-b (sampled every step_m) has ESDF distance >=
// requirement.at(q) (or >= clearance_m).
bool segment_clear(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Esdf& esdf,
                   const ClearanceRequirement& requirement, double step_m);
bool segment_clear(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Esdf& esdf,
                   double clearance_m, double step_m);

}  // namespace apace

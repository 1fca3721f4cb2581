#include "apace/frontend/astar.hpp"

#include "apace/core/stopwatch.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <utility>

namespace apace {
namespace {

std::string format_point(const Eigen::Vector3d& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.3f, %.3f, %.3f)", p.x(), p.y(), p.z());
  return buf;
}

// Heap order for std::push_heap/pop_heap: the smallest f on top; ties by voxel id so the
// expansion order is deterministic. A function object so that the comparison is inlined.
struct HeapAfter {
  template <class E>
  bool operator()(const E& a, const E& b) const noexcept {
    if (a.f != b.f) return a.f > b.f;
    return a.voxel > b.voxel;
  }
};

}  // namespace

void AStarSearch::configure(const Esdf& esdf, const AStarConfig& config) {
  esdf_ = nullptr;
  config_ = config;
  const OccupancyGrid& grid = esdf.grid();
  const std::int64_t n = grid.num_voxels();
  if (n <= 0 || n >= std::numeric_limits<std::int32_t>::max()) {
    g_.clear();
    return;  // search() reports kNotConfigured
  }
  size_ = grid.size();
  const std::size_t nv = static_cast<std::size_t>(n);
  if (g_.size() != nv) {
    // g_ and parent_ are only read where epoch_ marks them as written by the current search.
    g_.assign(nv, 0.0f);
    parent_.assign(nv, -1);
    epoch_.assign(nv, 0);
    current_epoch_ = 0;
  }
  // The heap holds lazily deleted duplicates; this covers practical searches (it may still
  // grow in pathological cases, since each expansion can push up to 26 entries).
  heap_.clear();
  heap_.reserve(nv + 32);
  traversable_.resize(nv);
  for (int k = 0; k < size_.z(); ++k) {
    for (int j = 0; j < size_.y(); ++j) {
      for (int i = 0; i < size_.x(); ++i) {
        const Eigen::Vector3i idx(i, j, k);
        traversable_[static_cast<std::size_t>(grid.linear(idx))] =
            esdf.voxel_distance(idx) >= config_.clearance_m ? 1 : 0;
      }
    }
  }
  // relax() opens at most a cube of (2 reach + 1)^3 voxels around each of two points.
  const auto reach = static_cast<std::size_t>(std::ceil(config_.clearance_m / grid.resolution_m())) + 1;
  opened_.clear();
  opened_.reserve(2 * (2 * reach + 1) * (2 * reach + 1) * (2 * reach + 1));
  requirement_ = ClearanceRequirement::everywhere(config_.clearance_m);
  const double res = grid.resolution_m();
  int s = 0;
  for (int dz = -1; dz <= 1; ++dz) {
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const int m = std::abs(dx) + std::abs(dy) + std::abs(dz);
        if (m == 0) continue;
        const auto dlin = static_cast<std::int32_t>(
            dx + static_cast<std::int64_t>(size_.x()) * (dy + static_cast<std::int64_t>(size_.y()) * dz));
        steps_[s++] = Step{dx, dy, dz, dlin, static_cast<float>(res * std::sqrt(static_cast<double>(m)))};
      }
    }
  }
  esdf_ = &esdf;
}

void AStarSearch::relax(const ClearanceRequirement& requirement) noexcept {
  for (const std::int32_t v : opened_) traversable_[static_cast<std::size_t>(v)] = 0;
  opened_.clear();
  requirement_ = requirement;
  requirement_.clearance_m = config_.clearance_m;
  if (esdf_ == nullptr) return;
  const OccupancyGrid& grid = esdf_->grid();
  const auto open_around = [&](const Eigen::Vector3d& p, double floor_m) {
    if (!(floor_m < config_.clearance_m)) return;
    const int reach = static_cast<int>(std::ceil((config_.clearance_m - floor_m) / grid.resolution_m()));
    // Measured from the end's voxel centre, which A* starts from: its floor is at most 0.9 x
    // that centre's distance (the centre may lie nearer the obstacle than the end itself), so
    // the voxels straight away from the obstacle open.
    const Eigen::Vector3i c = grid.index_of(p);
    const Eigen::Vector3d c_m = grid.center_of(c);
    if (grid.in_bounds(c)) floor_m = std::min(floor_m, 0.9 * std::max(0.0, esdf_->voxel_distance(c)));
    for (int dz = -reach; dz <= reach; ++dz) {
      for (int dy = -reach; dy <= reach; ++dy) {
        for (int dx = -reach; dx <= reach; ++dx) {
          const Eigen::Vector3i idx = c + Eigen::Vector3i(dx, dy, dz);
          if (!grid.in_bounds(idx)) continue;
          const auto v = static_cast<std::size_t>(grid.linear(idx));
          if (traversable_[v] != 0 || opened_.size() == opened_.capacity()) continue;
          const double need = std::min(config_.clearance_m, floor_m + (grid.center_of(idx) - c_m).norm());
          if (esdf_->voxel_distance(idx) >= need) {
            traversable_[v] = 1;
            opened_.push_back(static_cast<std::int32_t>(v));
          }
        }
      }
    }
  };
  open_around(requirement_.start_m, requirement_.start_floor_m);
  open_around(requirement_.goal_m, requirement_.goal_floor_m);
}

Status AStarSearch::search(const Eigen::Vector3d& start_m, const Eigen::Vector3d& goal_m,
                           std::vector<Eigen::Vector3d>* path, AStarStats* stats, double max_time_s) {
  if (path != nullptr) path->clear();
  if (stats != nullptr) *stats = AStarStats{};
  if (esdf_ == nullptr || g_.empty() ||
      static_cast<std::int64_t>(g_.size()) != esdf_->grid().num_voxels() ||
      esdf_->grid().size() != size_) {
    return make_error(ErrorCode::kNotConfigured, "A* search used before configure() with a non-empty map");
  }
  const OccupancyGrid& grid = esdf_->grid();

  // Start and goal must be inside the world and at least the (relaxed) clearance from
  // obstacles.
  const auto check = [&](const Eigen::Vector3d& p, const char* what, ErrorCode code) -> Status {
    if (!grid.inside_world(p)) {
      return make_error(code, std::string(what) + " " + format_point(p) + " is outside the world box " +
                                  format_point(grid.min_m()) + " - " + format_point(grid.max_m()));
    }
    const double d = esdf_->distance(p);
    const double clearance = requirement_.at(p);
    if (d < clearance) {
      char buf[96];
      std::snprintf(buf, sizeof buf, " is %.3f m from the nearest obstacle, clearance %.3f m", d, clearance);
      return make_error(code, std::string(what) + " " + format_point(p) + buf);
    }
    return {};
  };
  if (Status st = check(start_m, "start", ErrorCode::kStartInCollision); !st) return st;
  if (Status st = check(goal_m, "goal", ErrorCode::kGoalInCollision); !st) return st;

  // Snap to voxels; a point exactly on the max face belongs to the last voxel.
  const auto snap = [&](const Eigen::Vector3d& p) {
    Eigen::Vector3i idx = grid.index_of(p);
    for (int a = 0; a < 3; ++a) idx[a] = std::clamp(idx[a], 0, size_[a] - 1);
    return idx;
  };
  const Eigen::Vector3i start_idx = snap(start_m);
  const Eigen::Vector3i goal_idx = snap(goal_m);
  const auto start_v = static_cast<std::int32_t>(grid.linear(start_idx));
  const auto goal_v = static_cast<std::int32_t>(grid.linear(goal_idx));

  // New search id; the epoch array encodes 2*id (seen, g valid) and 2*id+1 (closed).
  if (current_epoch_ >= std::numeric_limits<std::uint32_t>::max() / 2 - 1) {
    std::fill(epoch_.begin(), epoch_.end(), 0u);
    current_epoch_ = 0;
  }
  ++current_epoch_;
  const std::uint32_t seen = 2 * current_epoch_;
  const std::uint32_t closed = seen + 1;

  const double res = grid.resolution_m();
  const Eigen::Vector3d goal_c = grid.center_of(goal_idx);
  const bool octile = config_.octile_heuristic;
  const double weight = std::max(1.0, config_.heuristic_weight);
  constexpr double kSqrt2 = 1.4142135623730951;
  constexpr double kSqrt3 = 1.7320508075688772;
  const auto heuristic = [&](int i, int j, int k) {
    const double dx = grid.min_m().x() + (i + 0.5) * res - goal_c.x();
    const double dy = grid.min_m().y() + (j + 0.5) * res - goal_c.y();
    const double dz = grid.min_m().z() + (k + 0.5) * res - goal_c.z();
    if (!octile) return static_cast<float>(weight * std::sqrt(dx * dx + dy * dy + dz * dz));
    // Octile: sorted |d| = a <= b <= c: a diagonal-3 steps, b - a diagonal-2, c - b straight.
    double a = std::abs(dx);
    double b = std::abs(dy);
    double c = std::abs(dz);
    if (a > b) std::swap(a, b);
    if (b > c) std::swap(b, c);
    if (a > b) std::swap(a, b);
    return static_cast<float>(weight * (a * kSqrt3 + (b - a) * kSqrt2 + (c - b)));
  };

  heap_.clear();
  const std::size_t su = static_cast<std::size_t>(start_v);
  g_[su] = 0.0f;
  parent_[su] = -1;
  epoch_[su] = seen;
  heap_.push_back(HeapEntry{heuristic(start_idx.x(), start_idx.y(), start_idx.z()), start_v});

  const std::int64_t nx = size_.x();
  const std::int64_t nxy = nx * size_.y();
  std::int64_t expansions = 0;
  const Stopwatch watch;
  bool found = start_v == goal_v;
  while (!found && !heap_.empty()) {
    std::pop_heap(heap_.begin(), heap_.end(), HeapAfter{});
    const std::int32_t v = heap_.back().voxel;
    heap_.pop_back();
    const std::size_t vu = static_cast<std::size_t>(v);
    if (epoch_[vu] == closed) continue;  // stale duplicate
    if (v == goal_v) {
      found = true;
      break;
    }
    if (max_time_s > 0.0 && (expansions & 255) == 0 && watch.elapsed_s() > max_time_s) {
      if (stats != nullptr) stats->expansions = expansions;
      return make_error(ErrorCode::kDeadlineExceeded,
                        "A* time budget of " + std::to_string(max_time_s) + " s ran out after " +
                            std::to_string(expansions) + " expansions");
    }
    if (expansions >= config_.max_expansions) {
      if (stats != nullptr) stats->expansions = expansions;
      return make_error(ErrorCode::kUnreachable,
                        "A* expansion budget of " + std::to_string(config_.max_expansions) +
                            " voxels ran out between " + format_point(start_m) + " and " +
                            format_point(goal_m));
    }
    epoch_[vu] = closed;
    ++expansions;
    const int k = static_cast<int>(v / nxy);
    const int j = static_cast<int>((v - k * nxy) / nx);
    const int i = static_cast<int>(v - k * nxy - j * nx);
    const float gv = g_[vu];
    for (const Step& s : steps_) {
      const int ni = i + s.dx;
      const int nj = j + s.dy;
      const int nk = k + s.dz;
      if (ni < 0 || nj < 0 || nk < 0 || ni >= size_.x() || nj >= size_.y() || nk >= size_.z()) continue;
      const std::int32_t w = v + s.dlin;
      const std::size_t wu = static_cast<std::size_t>(w);
      if (epoch_[wu] == closed) continue;
      if (!traversable_[wu] && w != goal_v) continue;  // the goal voxel passed its own check
      const float gw = gv + s.cost;
      if (epoch_[wu] == seen && gw >= g_[wu]) continue;
      epoch_[wu] = seen;
      g_[wu] = gw;
      parent_[wu] = v;
      heap_.push_back(HeapEntry{gw + heuristic(ni, nj, nk), w});
      std::push_heap(heap_.begin(), heap_.end(), HeapAfter{});
    }
  }
  if (stats != nullptr) stats->expansions = expansions;
  if (!found) {
    return make_error(ErrorCode::kUnreachable, "no collision-free grid path from " + format_point(start_m) +
                                                   " to " + format_point(goal_m) + " with clearance " +
                                                   std::to_string(config_.clearance_m) + " m");
  }

  // Walk back from the goal: exact goal, interior voxel centres, exact start.
  const auto centre = [&](std::int32_t v) {
    const int k = static_cast<int>(v / nxy);
    const int j = static_cast<int>((v - k * nxy) / nx);
    const int i = static_cast<int>(v - k * nxy - j * nx);
    return grid.center_of(Eigen::Vector3i(i, j, k));
  };
  if (path != nullptr) path->push_back(goal_m);
  double length = 0.0;
  Eigen::Vector3d prev = goal_m;
  if (goal_v != start_v) {
    for (std::int32_t v = parent_[static_cast<std::size_t>(goal_v)]; v != start_v;
         v = parent_[static_cast<std::size_t>(v)]) {
      const Eigen::Vector3d c = centre(v);
      length += (c - prev).norm();
      prev = c;
      if (path != nullptr) path->push_back(c);
    }
  }
  length += (start_m - prev).norm();
  if (path != nullptr) {
    path->push_back(start_m);
    std::reverse(path->begin(), path->end());
  }
  if (stats != nullptr) stats->path_length_m = length;
  return {};
}

bool segment_clear(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Esdf& esdf,
                   double clearance_m, double step_m) {
  return segment_clear(a, b, esdf, ClearanceRequirement::everywhere(clearance_m), step_m);
}

bool segment_clear(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Esdf& esdf,
                   const ClearanceRequirement& requirement, double step_m) {
  if (!(step_m > 0.0) || !std::isfinite(step_m)) step_m = 0.5 * esdf.grid().resolution_m();
  const double len = (b - a).norm();
  if (!std::isfinite(len)) return false;
  const double steps = std::ceil(len / step_m);
  const auto n = static_cast<std::int64_t>(std::min(steps, 1.0e8));
  for (std::int64_t q = 0; q <= n; ++q) {
    const double t = n == 0 ? 0.0 : static_cast<double>(q) / static_cast<double>(n);
    const Eigen::Vector3d point = a + t * (b - a);
    if (!(esdf.distance(point) >= requirement.at(point))) return false;
  }
  return true;
}

std::vector<Eigen::Vector3d> shortcut_path(const std::vector<Eigen::Vector3d>& path,
                                           const Esdf& esdf, double clearance_m) {
  return shortcut_path(path, esdf, ClearanceRequirement::everywhere(clearance_m));
}

std::vector<Eigen::Vector3d> shortcut_path(const std::vector<Eigen::Vector3d>& path, const Esdf& esdf,
                                           const ClearanceRequirement& requirement) {
  if (path.size() < 3) return path;
  const double step = 0.5 * esdf.grid().resolution_m();
  std::vector<Eigen::Vector3d> out;
  out.reserve(path.size());
  std::size_t cur = 0;
  out.push_back(path[0]);
  while (cur + 1 < path.size()) {
    // Farthest later point reachable by a clear straight segment; the next point otherwise.
    std::size_t next = cur + 1;
    for (std::size_t cand = path.size() - 1; cand > cur + 1; --cand) {
      if (segment_clear(path[cur], path[cand], esdf, requirement, step)) {
        next = cand;
        break;
      }
    }
    out.push_back(path[next]);
    cur = next;
  }
  return out;
}

}  // namespace apace

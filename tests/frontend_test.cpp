#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <queue>
#include <vector>

#include "apace/core/rng.hpp"
#include "apace/core/stopwatch.hpp"
#include "apace/frontend/astar.hpp"

namespace apace {
namespace {

// Independent reference: Dijkstra over the same 26-connected graph of traversable voxels
// (ESDF at the centre >= clearance), step cost = resolution * {1, sqrt2, sqrt3}.
double dijkstra_cost(const Esdf& esdf, double clearance, const Eigen::Vector3i& s, const Eigen::Vector3i& t) {
  const OccupancyGrid& g = esdf.grid();
  const Eigen::Vector3i n = g.size();
  const auto lin = [&](const Eigen::Vector3i& v) { return static_cast<std::size_t>(g.linear(v)); };
  std::vector<double> dist(static_cast<std::size_t>(g.num_voxels()), std::numeric_limits<double>::infinity());
  using Item = std::pair<double, Eigen::Vector3i>;
  auto cmp = [](const Item& a, const Item& b) { return a.first > b.first; };
  std::priority_queue<Item, std::vector<Item>, decltype(cmp)> pq(cmp);
  dist[lin(s)] = 0.0;
  pq.push({0.0, s});
  while (!pq.empty()) {
    const auto [d, v] = pq.top();
    pq.pop();
    if (d > dist[lin(v)]) continue;
    if (v == t) return d;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const Eigen::Vector3i w = v + Eigen::Vector3i(dx, dy, dz);
          if (w == v || (w.array() < 0).any() || (w.array() >= n.array()).any()) continue;
          if (esdf.voxel_distance(w) < clearance) continue;
          const double nd = d + g.resolution_m() * std::sqrt(static_cast<double>(dx * dx + dy * dy + dz * dz));
          if (nd < dist[lin(w)]) {
            dist[lin(w)] = nd;
            pq.push({nd, w});
          }
        }
  }
  return std::numeric_limits<double>::infinity();
}

double polyline_len(const std::vector<Eigen::Vector3d>& p) {
  double len = 0.0;
  for (std::size_t i = 1; i < p.size(); ++i) len += (p[i] - p[i - 1]).norm();
  return len;
}

OccupancyGrid room_with_boxes() {
  OccupancyGrid g(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(8, 5, 2), 0.1);
  g.add_box(Eigen::Vector3d(2.5, 2.0, 1.0), Eigen::Vector3d(0.6, 3.0, 2.0), 0.0);
  g.add_box(Eigen::Vector3d(5.0, 3.2, 1.0), Eigen::Vector3d(0.8, 3.2, 2.0), 0.5);
  g.add_box(Eigen::Vector3d(6.5, 1.0, 0.6), Eigen::Vector3d(0.5, 0.5, 1.2), 0.0);
  return g;
}

TEST(AStar, OptimalVersusDijkstraOnRandomGrids) {
  int reachable = 0;
  int unreachable = 0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    Rng rng(seed);
    OccupancyGrid grid(Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d(1.8, 2.2, 1.2), 0.2);  // 14 x 11 x 6
    for (int k = 0; k < grid.size().z(); ++k)
      for (int j = 0; j < grid.size().y(); ++j)
        for (int i = 0; i < grid.size().x(); ++i)
          if (rng.uniform01() < 0.12 + 0.03 * static_cast<double>(seed)) grid.set_occupied({i, j, k}, true);
    grid.add_box(Eigen::Vector3d(rng.uniform(-1, 1.8), rng.uniform(0, 2.2), 0.6), Eigen::Vector3d(0.3, 1.5, 1.2),
                 rng.uniform(-1, 1));
    const Esdf esdf(grid);
    const double clearance = seed % 3 == 0 ? 0.1 : 0.25;
    AStarSearch astar;
    astar.configure(esdf, AStarConfig{clearance, 1'000'000});
    AStarSearch octile;
    AStarConfig octile_cfg{clearance, 1'000'000};
    octile_cfg.octile_heuristic = true;
    octile.configure(esdf, octile_cfg);
    std::vector<Eigen::Vector3i> free;
    for (int k = 0; k < grid.size().z(); ++k)
      for (int j = 0; j < grid.size().y(); ++j)
        for (int i = 0; i < grid.size().x(); ++i)
          if (esdf.voxel_distance({i, j, k}) >= clearance) free.emplace_back(i, j, k);
    ASSERT_GT(free.size(), 20u);
    for (int q = 0; q < 25; ++q) {
      const Eigen::Vector3i s = free[rng.below(free.size())];
      const Eigen::Vector3i t = free[rng.below(free.size())];
      const Eigen::Vector3d sp = grid.center_of(s);
      const Eigen::Vector3d tp = grid.center_of(t);
      std::vector<Eigen::Vector3d> path;
      AStarStats stats;
      const Status st = astar.search(sp, tp, &path, &stats);
      std::vector<Eigen::Vector3d> octile_path;
      AStarStats octile_stats;
      const Status octile_st = octile.search(sp, tp, &octile_path, &octile_stats);
      const double ref = dijkstra_cost(esdf, clearance, s, t);
      if (!std::isfinite(ref)) {
        ASSERT_FALSE(st) << "seed " << seed << " query " << q;
        EXPECT_EQ(st.error().code, ErrorCode::kUnreachable);
        ASSERT_FALSE(octile_st);
        EXPECT_EQ(octile_st.error().code, ErrorCode::kUnreachable);
        ++unreachable;
        continue;
      }
      ASSERT_TRUE(st) << st.error().message;
      ASSERT_TRUE(octile_st) << octile_st.error().message;
      ++reachable;
      EXPECT_NEAR(stats.path_length_m, ref, 1e-4 * ref + 1e-9) << "seed " << seed << " query " << q;
      EXPECT_NEAR(octile_stats.path_length_m, ref, 1e-4 * ref + 1e-9) << "seed " << seed << " query " << q;
      EXPECT_LE(octile_stats.expansions, stats.expansions);
      EXPECT_NEAR(polyline_len(path), stats.path_length_m, 1e-9);
      ASSERT_GE(path.size(), 2u);
      EXPECT_EQ(path.front(), sp);
      EXPECT_EQ(path.back(), tp);
      for (std::size_t i = 1; i < path.size(); ++i) {
        const Eigen::Vector3i a = grid.index_of(path[i - 1]);
        const Eigen::Vector3i b = grid.index_of(path[i]);
        EXPECT_LE((a - b).cwiseAbs().maxCoeff(), 1);  // 26-neighbours
        EXPECT_GE(esdf.voxel_distance(b), clearance);
      }
    }
  }
  EXPECT_GT(reachable, 50);
  EXPECT_GT(unreachable, 0);  // the dense seeds produce disconnected pockets
}

TEST(AStar, PathStartsAndEndsAtExactPoints) {
  const OccupancyGrid grid = room_with_boxes();
  const Esdf esdf(grid);
  AStarSearch astar;
  astar.configure(esdf, AStarConfig{0.3, 2'000'000});
  const Eigen::Vector3d s(0.73, 0.61, 1.02);
  const Eigen::Vector3d t(7.41, 4.33, 0.88);
  std::vector<Eigen::Vector3d> path;
  AStarStats stats;
  ASSERT_TRUE(astar.search(s, t, &path, &stats));
  EXPECT_EQ(path.front(), s);
  EXPECT_EQ(path.back(), t);
  EXPECT_GT(path.size(), 10u);
  for (std::size_t i = 1; i + 1 < path.size(); ++i) {
    const Eigen::Vector3d c = grid.center_of(grid.index_of(path[i]));
    EXPECT_LT((c - path[i]).norm(), 1e-9);  // interior points are voxel centres
  }
  EXPECT_GT(stats.expansions, 0);
  EXPECT_GE(stats.path_length_m, (t - s).norm());
  // Same voxel: start and goal only.
  ASSERT_TRUE(astar.search(s, s + Eigen::Vector3d(0.01, 0, 0), &path, &stats));
  EXPECT_EQ(path.size(), 2u);
}

TEST(AStar, ReusedSearchMatchesFreshSearch) {
  const OccupancyGrid grid = room_with_boxes();
  const Esdf esdf(grid);
  AStarSearch reused;
  reused.configure(esdf, AStarConfig{0.3, 2'000'000});
  Rng rng(11);
  for (int q = 0; q < 12; ++q) {
    const Eigen::Vector3d s(rng.uniform(0.4, 1.5), rng.uniform(0.4, 4.6), rng.uniform(0.4, 1.6));
    const Eigen::Vector3d t(rng.uniform(6.8, 7.6), rng.uniform(2.0, 4.6), rng.uniform(0.4, 1.6));
    AStarSearch fresh;
    fresh.configure(esdf, AStarConfig{0.3, 2'000'000});
    std::vector<Eigen::Vector3d> a;
    std::vector<Eigen::Vector3d> b;
    const Status sa = reused.search(s, t, &a);
    const Status sb = fresh.search(s, t, &b);
    ASSERT_EQ(sa.has_value(), sb.has_value());
    EXPECT_EQ(a, b);
  }
}

TEST(AStar, ErrorCodes) {
  OccupancyGrid grid(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(4, 3, 2), 0.1);
  grid.add_box(Eigen::Vector3d(1.0, 1.5, 1.0), Eigen::Vector3d(0.6, 0.6, 0.6), 0.0);
  const Esdf esdf(grid);
  AStarSearch astar;
  std::vector<Eigen::Vector3d> path;
  const Eigen::Vector3d free_a(0.5, 0.5, 1.0);
  const Eigen::Vector3d free_b(3.5, 2.5, 1.0);
  const Eigen::Vector3d in_box(1.0, 1.5, 1.0);
  const Eigen::Vector3d outside(-0.5, 1.0, 1.0);

  Status st = astar.search(free_a, free_b, &path);
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().code, ErrorCode::kNotConfigured);

  astar.configure(esdf, AStarConfig{0.3, 2'000'000});
  ASSERT_TRUE(astar.search(free_a, free_b, &path));

  st = astar.search(in_box, free_b, &path);
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().code, ErrorCode::kStartInCollision);
  EXPECT_NE(st.error().message.find("(1.000, 1.500, 1.000)"), std::string::npos) << st.error().message;
  EXPECT_TRUE(path.empty());

  st = astar.search(free_a, in_box, &path);
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().code, ErrorCode::kGoalInCollision);
  EXPECT_NE(st.error().message.find("(1.000, 1.500, 1.000)"), std::string::npos) << st.error().message;

  st = astar.search(outside, free_b, &path);
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().code, ErrorCode::kStartInCollision);
  EXPECT_NE(st.error().message.find("outside"), std::string::npos) << st.error().message;

  st = astar.search(free_a, Eigen::Vector3d(2.0, 1.0, 2.5), &path);
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().code, ErrorCode::kGoalInCollision);

  // Free voxel but closer than the clearance to the floor.
  st = astar.search(Eigen::Vector3d(2.0, 1.0, 0.15), free_b, &path);
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().code, ErrorCode::kStartInCollision);

  st = astar.search(Eigen::Vector3d(2.0, std::nan(""), 1.0), free_b, &path);
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().code, ErrorCode::kStartInCollision);

  // A wall splitting the room.
  OccupancyGrid split = grid;
  split.add_box(Eigen::Vector3d(2.0, 1.5, 1.0), Eigen::Vector3d(0.2, 3.2, 2.2), 0.0);
  const Esdf split_esdf(split);
  AStarSearch blocked;
  blocked.configure(split_esdf, AStarConfig{0.3, 2'000'000});
  AStarStats stats;
  st = blocked.search(free_a, free_b, &path, &stats);
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().code, ErrorCode::kUnreachable);
  EXPECT_GT(stats.expansions, 100);
  EXPECT_TRUE(path.empty());
}

TEST(AStar, ARelaxedStartOpensOnlyTheWayOutOfItsCorner) {
  OccupancyGrid grid(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(4, 3, 2), 0.1);
  const Esdf esdf(grid);
  AStarSearch astar;
  astar.configure(esdf, AStarConfig{0.4, 2'000'000});
  std::vector<Eigen::Vector3d> path;
  const Eigen::Vector3d start(2.0, 0.15, 1.0);  // 0.15 m from the y = 0 wall
  const Eigen::Vector3d goal(2.0, 2.0, 1.0);
  Status st = astar.search(start, goal, &path);
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().code, ErrorCode::kStartInCollision);

  const auto relaxed = ClearanceRequirement::around(0.4, start, 0.9 * esdf.distance(start), goal, 1.0);
  astar.relax(relaxed);
  ASSERT_TRUE(astar.search(start, goal, &path)) << "relaxed near the start";
  ASSERT_GE(path.size(), 2u);
  for (const Eigen::Vector3d& p : path) {
    // Every waypoint keeps the requirement at its place (voxel centres, up to half a diagonal).
    EXPECT_GE(esdf.distance(p) + 0.5 * std::sqrt(3.0) * 0.1, relaxed.at(p)) << p.transpose();
  }
  // Along the wall the relaxation does not reach: a goal 0.15 m from the wall 1.5 m further on
  // stays unreachable at 0.4 m.
  st = astar.search(start, Eigen::Vector3d(3.5, 0.15, 1.0), &path);
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().code, ErrorCode::kGoalInCollision);
  // relax() with no floors undoes it.
  astar.relax(ClearanceRequirement::everywhere(0.4));
  EXPECT_FALSE(astar.search(start, goal, &path));
}

TEST(AStar, RespectsTheExpansionBudget) {
  OccupancyGrid grid(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(12, 12, 3), 0.1);
  const Esdf esdf(grid);
  AStarSearch astar;
  astar.configure(esdf, AStarConfig{0.3, 25});
  std::vector<Eigen::Vector3d> path;
  AStarStats stats;
  const Eigen::Vector3d s(0.5, 0.5, 1.5);
  const Eigen::Vector3d t(11.5, 11.5, 1.5);
  Stopwatch sw;
  const Status st = astar.search(s, t, &path, &stats);
  const double elapsed = sw.elapsed_s();
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().code, ErrorCode::kUnreachable);
  EXPECT_NE(st.error().message.find("budget"), std::string::npos) << st.error().message;
  EXPECT_LE(stats.expansions, 25);
  EXPECT_LT(elapsed, 0.25);  // generous: a 25-expansion search takes microseconds
  astar.configure(esdf, AStarConfig{0.3, 2'000'000});
  EXPECT_TRUE(astar.search(s, t, &path, &stats));
  EXPECT_GT(stats.expansions, 25);
}

TEST(Shortcut, SegmentsClearAndNotLonger) {
  const OccupancyGrid grid = room_with_boxes();
  const Esdf esdf(grid);
  AStarSearch astar;
  astar.configure(esdf, AStarConfig{0.4, 2'000'000});
  Rng rng(21);
  for (int q = 0; q < 8; ++q) {
    const Eigen::Vector3d s(rng.uniform(0.5, 1.5), rng.uniform(0.5, 4.5), rng.uniform(0.5, 1.5));
    const Eigen::Vector3d t(rng.uniform(6.9, 7.5), rng.uniform(2.0, 4.5), rng.uniform(0.5, 1.5));
    std::vector<Eigen::Vector3d> path;
    ASSERT_TRUE(astar.search(s, t, &path)) << q;
    const double clearance = 0.3;
    const auto short_path = shortcut_path(path, esdf, clearance);
    ASSERT_GE(short_path.size(), 2u);
    EXPECT_LT(short_path.size(), path.size());
    EXPECT_EQ(short_path.front(), path.front());
    EXPECT_EQ(short_path.back(), path.back());
    EXPECT_LE(polyline_len(short_path), polyline_len(path) + 1e-9);
    for (std::size_t i = 1; i < short_path.size(); ++i) {
      EXPECT_TRUE(segment_clear(short_path[i - 1], short_path[i], esdf, clearance, 0.5 * grid.resolution_m()))
          << "query " << q << " segment " << i;
    }
    // The walls at x = 2.5 and x = 5 force at least one corner each.
    EXPECT_GE(short_path.size(), 3u);
  }
}

TEST(Shortcut, SegmentClear) {
  const OccupancyGrid grid = room_with_boxes();
  const Esdf esdf(grid);
  EXPECT_TRUE(segment_clear(Eigen::Vector3d(0.5, 4.5, 1.0), Eigen::Vector3d(3.0, 4.5, 1.0), esdf, 0.3, 0.05));
  EXPECT_FALSE(segment_clear(Eigen::Vector3d(1.0, 1.0, 1.0), Eigen::Vector3d(4.0, 1.0, 1.0), esdf, 0.3, 0.05));
  EXPECT_FALSE(segment_clear(Eigen::Vector3d(1.0, 1.0, 1.0), Eigen::Vector3d(1.0, 1.0, 3.0), esdf, 0.3, 0.05));
  EXPECT_TRUE(segment_clear(Eigen::Vector3d(1.0, 1.0, 1.0), Eigen::Vector3d(1.0, 1.0, 1.0), esdf, 0.3, 0.05));
  // Short paths are returned unchanged.
  const std::vector<Eigen::Vector3d> two = {Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(1, 2, 1)};
  EXPECT_EQ(shortcut_path(two, esdf, 0.3), two);
}

}  // namespace
}  // namespace apace

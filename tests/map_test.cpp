#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "apace/core/rng.hpp"
#include "apace/map/esdf.hpp"
#include "apace/map/line_of_sight.hpp"
#include "apace/map/occupancy_grid.hpp"

namespace apace {
namespace {

// A random small world: grid of nx*ny*nz voxels, random single voxels plus random boxes.
OccupancyGrid random_grid(Rng& rng, const Eigen::Vector3i& n, double res, double p_voxel, int boxes) {
  const Eigen::Vector3d min(rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-1, 1));
  const Eigen::Vector3d max = min + n.cast<double>() * res;
  OccupancyGrid grid(min, max, res);
  EXPECT_EQ(grid.size(), n);
  for (int k = 0; k < n.z(); ++k)
    for (int j = 0; j < n.y(); ++j)
      for (int i = 0; i < n.x(); ++i)
        if (rng.uniform01() < p_voxel) grid.set_occupied({i, j, k}, true);
  const Eigen::Vector3d extent = max - min;
  for (int b = 0; b < boxes; ++b) {
    const Eigen::Vector3d c = min + extent.cwiseProduct(Eigen::Vector3d(rng.uniform01(), rng.uniform01(), rng.uniform01()));
    const Eigen::Vector3d s(rng.uniform(0.05, 0.4) * extent.x(), rng.uniform(0.05, 0.4) * extent.y(),
                            rng.uniform(0.05, 0.6) * extent.z());
    grid.add_box(c, s, rng.uniform(-std::numbers::pi, std::numbers::pi), rng.uniform(0.0, 0.5 * res));
  }
  return grid;
}

// Brute-force signed distance at a voxel centre. Free: distance to the nearest occupied voxel
// centre, the one-voxel wall shell outside the grid included (the nearest wall voxel is always
// in that shell). Occupied: minus the distance to the nearest free voxel centre (free voxels
// only exist inside the grid). NaN when an occupied voxel has no free voxel anywhere.
double brute_signed(const OccupancyGrid& g, const Eigen::Vector3i& idx) {
  const Eigen::Vector3i n = g.size();
  const bool occ = g.occupied(idx);
  double best = std::numeric_limits<double>::infinity();
  const int lo = occ ? 0 : -1;
  for (int k = lo; k < n.z() - lo; ++k)
    for (int j = lo; j < n.y() - lo; ++j)
      for (int i = lo; i < n.x() - lo; ++i) {
        const Eigen::Vector3i o(i, j, k);
        if (g.occupied(o) == occ) continue;
        best = std::min(best, (o - idx).cast<double>().norm());
      }
  if (!std::isfinite(best)) return std::numeric_limits<double>::quiet_NaN();
  return (occ ? -best : best) * g.resolution_m();
}

// Padded-voxel coordinate fractional parts away from 0/1 (the interpolant's kinks).
bool away_from_kinks(const OccupancyGrid& g, const Eigen::Vector3d& p, double margin) {
  for (int a = 0; a < 3; ++a) {
    const double u = (p[a] - g.min_m()[a]) / g.resolution_m() + 0.5;
    const double fr = u - std::floor(u);
    if (fr < margin || fr > 1.0 - margin) return false;
  }
  return true;
}

TEST(OccupancyGrid, GeometryAndBounds) {
  OccupancyGrid g(Eigen::Vector3d(-1.0, 0.0, 0.5), Eigen::Vector3d(0.1, 2.05, 1.5), 0.1);
  // 1.1 / 0.1 is 11.000000000000002 in doubles: still 11 voxels. 2.05 / 0.1 rounds up to 21.
  EXPECT_EQ(g.size(), Eigen::Vector3i(11, 21, 10));
  EXPECT_EQ(g.num_voxels(), 11 * 21 * 10);
  EXPECT_NEAR(g.max_m().y(), 2.1, 1e-12);  // snapped to whole voxels
  EXPECT_TRUE(g.center_of({0, 0, 0}).isApprox(Eigen::Vector3d(-0.95, 0.05, 0.55)));
  EXPECT_EQ(g.index_of(Eigen::Vector3d(-0.95, 0.05, 0.55)), Eigen::Vector3i(0, 0, 0));
  EXPECT_EQ(g.index_of(Eigen::Vector3d(-1.05, 0.05, 0.55)), Eigen::Vector3i(-1, 0, 0));
  EXPECT_EQ(g.index_of(g.center_of({7, 13, 4})), Eigen::Vector3i(7, 13, 4));
  EXPECT_TRUE(g.occupied({-1, 0, 0}));
  EXPECT_TRUE(g.occupied({0, 21, 0}));
  EXPECT_FALSE(g.occupied({0, 20, 9}));
  g.set_occupied({3, 4, 5}, true);
  EXPECT_TRUE(g.occupied({3, 4, 5}));
  g.set_occupied({99, 4, 5}, false);  // ignored
  EXPECT_TRUE(g.occupied({99, 4, 5}));
  EXPECT_TRUE(g.inside_world(Eigen::Vector3d(-1.0, 0.0, 0.5)));
  EXPECT_FALSE(g.inside_world(Eigen::Vector3d(-1.0001, 0.0, 0.5)));
  EXPECT_FALSE(g.inside_world(Eigen::Vector3d(0.0, std::nan(""), 1.0)));
  EXPECT_EQ(OccupancyGrid(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 0.2).size(),
            Eigen::Vector3i(1, 1, 1));
}

TEST(OccupancyGrid, AddBoxWithYawMarksExactlyTheCentresInside) {
  Rng rng(7);
  for (int trial = 0; trial < 60; ++trial) {
    OccupancyGrid g(Eigen::Vector3d(-1.5, -1.0, 0.0), Eigen::Vector3d(1.5, 1.5, 1.0), 0.1);
    const Eigen::Vector3d c(rng.uniform(-1.8, 1.8), rng.uniform(-1.3, 1.8), rng.uniform(-0.2, 1.2));
    const Eigen::Vector3d s(rng.uniform(0.05, 1.5), rng.uniform(0.05, 1.5), rng.uniform(0.05, 1.0));
    const double yaw = rng.uniform(-4.0, 4.0);
    const double infl = trial % 3 == 0 ? 0.0 : rng.uniform(0.0, 0.3);
    g.add_box(c, s, yaw, infl);
    const Eigen::Matrix3d r_world_box = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Vector3d half = s / 2 + Eigen::Vector3d::Constant(infl);
    int inside = 0;
    int skipped = 0;
    for (int k = 0; k < g.size().z(); ++k)
      for (int j = 0; j < g.size().y(); ++j)
        for (int i = 0; i < g.size().x(); ++i) {
          const Eigen::Vector3d local = r_world_box.transpose() * (g.center_of({i, j, k}) - c);
          const double margin = (half - local.cwiseAbs()).minCoeff();
          if (std::abs(margin) < 1e-9) {
            ++skipped;
            continue;
          }
          const bool expect = margin > 0;
          inside += expect ? 1 : 0;
          ASSERT_EQ(g.occupied({i, j, k}), expect) << "trial " << trial << " voxel " << i << " " << j << " " << k;
        }
    EXPECT_LT(skipped, 5);
    if (trial == 0) {
      EXPECT_GT(inside, 0);
    }
  }
}

TEST(Esdf, MatchesBruteForceOnRandomGrids) {
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    Rng rng(seed);
    const double res = seed % 2 == 0 ? 0.1 : 0.25;
    const Eigen::Vector3i n(12, 9, 7);
    const OccupancyGrid grid = random_grid(rng, n, res, 0.02 + 0.04 * static_cast<double>(seed), 3);
    const Esdf esdf(grid);
    int n_occ = 0;
    // Indices -1 and n are the implicit wall voxels: voxel_distance() reports their (negative)
    // signed distance too, which the interpolant uses between the border centres and the faces.
    for (int k = -1; k <= n.z(); ++k)
      for (int j = -1; j <= n.y(); ++j)
        for (int i = -1; i <= n.x(); ++i) {
          const Eigen::Vector3i idx(i, j, k);
          const double expect = brute_signed(grid, idx);
          n_occ += grid.in_bounds(idx) && grid.occupied(idx) ? 1 : 0;
          ASSERT_NEAR(esdf.voxel_distance(idx), expect, 1e-5)
              << "seed " << seed << " voxel " << i << " " << j << " " << k << " occ " << grid.occupied(idx);
        }
    EXPECT_GT(n_occ, 0) << "seed " << seed;
  }
}

TEST(Esdf, MatchesBruteForceOnDegenerateShapes) {
  // Thin grids (one voxel along an axis), nearly full grids and a single free voxel.
  Rng rng(99);
  const Eigen::Vector3i shapes[] = {{5, 1, 3}, {1, 1, 1}, {1, 7, 1}, {9, 4, 1}, {6, 6, 6}};
  for (const auto& n : shapes) {
    for (double p : {0.0, 0.3, 0.9}) {
      const OccupancyGrid grid = random_grid(rng, n, 0.2, p, 0);
      const Esdf esdf(grid);
      for (int k = -1; k <= n.z(); ++k)
        for (int j = -1; j <= n.y(); ++j)
          for (int i = -1; i <= n.x(); ++i) {
            const double expect = brute_signed(grid, {i, j, k});
            if (std::isnan(expect)) {
              EXPECT_LT(esdf.voxel_distance({i, j, k}), 0.0);  // no free voxel anywhere
              continue;
            }
            ASSERT_NEAR(esdf.voxel_distance({i, j, k}), expect, 1e-5) << n.transpose() << " p " << p;
          }
    }
  }
}

TEST(Esdf, EmptyRoomDistanceIsTheWallDistance) {
  OccupancyGrid grid(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(5, 3, 2), 0.5);
  const Esdf esdf(grid);
  const Eigen::Vector3i n = grid.size();
  for (int k = 0; k < n.z(); ++k)
    for (int j = 0; j < n.y(); ++j)
      for (int i = 0; i < n.x(); ++i) {
        const int m = std::min({i + 1, n.x() - i, j + 1, n.y() - j, k + 1, n.z() - k});
        EXPECT_NEAR(esdf.voxel_distance({i, j, k}), 0.5 * m, 1e-6);
      }
  // The interpolant crosses zero on the world box faces next to free voxels.
  EXPECT_NEAR(esdf.distance(Eigen::Vector3d(0.0, 1.25, 0.75)), 0.0, 1e-6);
  EXPECT_NEAR(esdf.distance(Eigen::Vector3d(5.0, 1.25, 0.75)), 0.0, 1e-6);
  EXPECT_NEAR(esdf.distance(Eigen::Vector3d(2.25, 0.0, 0.75)), 0.0, 1e-6);
  EXPECT_NEAR(esdf.distance(Eigen::Vector3d(2.25, 3.0, 0.75)), 0.0, 1e-6);
  EXPECT_NEAR(esdf.distance(Eigen::Vector3d(2.25, 1.25, 0.0)), 0.0, 1e-6);
  EXPECT_NEAR(esdf.distance(Eigen::Vector3d(2.25, 1.25, 2.0)), 0.0, 1e-6);
  EXPECT_NEAR(esdf.voxel_distance({-1, 2, 1}), -0.5, 1e-6);  // wall voxel next to a free one
  EXPECT_NEAR(esdf.voxel_distance({-1, -1, 1}), -0.5 * std::sqrt(2.0), 1e-6);
  EXPECT_NEAR(esdf.distance(Eigen::Vector3d(0.25, 1.25, 0.75)), 0.5, 1e-6);
}

TEST(Esdf, TrilinearEqualsVoxelValueAtCentres) {
  Rng rng(3);
  const OccupancyGrid grid = random_grid(rng, {12, 9, 7}, 0.1, 0.1, 3);
  const Esdf esdf(grid);
  for (int k = 0; k < 7; ++k)
    for (int j = 0; j < 9; ++j)
      for (int i = 0; i < 12; ++i) {
        const Eigen::Vector3i idx(i, j, k);
        ASSERT_NEAR(esdf.distance(grid.center_of(idx)), esdf.voxel_distance(idx), 1e-6);
      }
  // Half way between two centres along x: the mean of the two.
  const Eigen::Vector3d mid = 0.5 * (grid.center_of({4, 4, 3}) + grid.center_of({5, 4, 3}));
  EXPECT_NEAR(esdf.distance(mid), 0.5 * (esdf.voxel_distance({4, 4, 3}) + esdf.voxel_distance({5, 4, 3})), 1e-6);
}

TEST(Esdf, GradientMatchesFiniteDifferences) {
  for (std::uint64_t seed = 10; seed < 14; ++seed) {
    Rng rng(seed);
    const OccupancyGrid grid = random_grid(rng, {12, 9, 7}, 0.2, 0.08, 3);
    const Esdf esdf(grid);
    const Eigen::Vector3d lo = grid.min_m();
    const Eigen::Vector3d ext = grid.max_m() - grid.min_m();
    int checked = 0;
    for (int t = 0; t < 400; ++t) {
      // Inside and up to 0.5 m outside the box.
      const Eigen::Vector3d p = lo - Eigen::Vector3d::Constant(0.5) +
                                Eigen::Vector3d(rng.uniform01(), rng.uniform01(), rng.uniform01())
                                    .cwiseProduct(ext + Eigen::Vector3d::Constant(1.0));
      const Eigen::Vector3d q = p.cwiseMax(grid.min_m()).cwiseMin(grid.max_m());
      if (!away_from_kinks(grid, q, 1e-3)) continue;
      if ((p - q).norm() > 0 && ((p - q).cwiseAbs().array() > 0 && (p - q).cwiseAbs().array() < 1e-4).any()) continue;
      Eigen::Vector3d grad;
      const double d = esdf.distance_and_gradient(p, &grad);
      EXPECT_DOUBLE_EQ(d, esdf.distance(p));
      const double h = 1e-7;
      for (int a = 0; a < 3; ++a) {
        Eigen::Vector3d e = Eigen::Vector3d::Zero();
        e[a] = h;
        const double fd = (esdf.distance(p + e) - esdf.distance(p - e)) / (2 * h);
        ASSERT_NEAR(grad[a], fd, 1e-5) << "seed " << seed << " p " << p.transpose() << " axis " << a;
      }
      ++checked;
    }
    EXPECT_GT(checked, 300);
  }
}

TEST(Esdf, OutsideTheWorldIsNegativeWithInwardGradient) {
  Rng rng(5);
  const OccupancyGrid grid = random_grid(rng, {12, 9, 7}, 0.2, 0.05, 2);
  const Esdf esdf(grid);
  const Eigen::Vector3d lo = grid.min_m();
  const Eigen::Vector3d hi = grid.max_m();
  for (int t = 0; t < 500; ++t) {
    Eigen::Vector3d p(rng.uniform(lo.x() - 2, hi.x() + 2), rng.uniform(lo.y() - 2, hi.y() + 2),
                      rng.uniform(lo.z() - 2, hi.z() + 2));
    if (grid.inside_world(p)) continue;
    Eigen::Vector3d grad;
    const double d = esdf.distance_and_gradient(p, &grad);
    const Eigen::Vector3d q = p.cwiseMax(lo).cwiseMin(hi);
    EXPECT_LE(d, -(p - q).norm() + 1e-9) << p.transpose();
    for (int a = 0; a < 3; ++a) {
      if (p[a] < lo[a]) {
        EXPECT_GT(grad[a], 0.0);
      }
      if (p[a] > hi[a]) {
        EXPECT_LT(grad[a], 0.0);
      }
    }
  }
  // Continuous across a face, and <= 0 on it.
  const Eigen::Vector3d face(lo.x(), 0.5 * (lo.y() + hi.y()) + 0.013, 0.5 * (lo.z() + hi.z()) + 0.007);
  const Eigen::Vector3d dx(1e-9, 0, 0);
  EXPECT_LE(esdf.distance(face), 1e-12);
  EXPECT_NEAR(esdf.distance(face - dx), esdf.distance(face + dx), 1e-6);
  // Far away: large negative, no overflow.
  EXPECT_LT(esdf.distance(Eigen::Vector3d(1e12, 0, 0)), -1e11);
}

// Signed distance to a yawed box (test-local: the map module knows no scenario types).
double box_distance(const Eigen::Vector3d& c, const Eigen::Vector3d& size, double yaw, const Eigen::Vector3d& p) {
  const Eigen::Vector3d d = p - c;
  const double cy = std::cos(yaw), sy = std::sin(yaw);
  const Eigen::Vector3d local(cy * d.x() + sy * d.y(), -sy * d.x() + cy * d.y(), d.z());
  const Eigen::Vector3d q = local.cwiseAbs() - 0.5 * size;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

struct RandomBox {
  Eigen::Vector3d c, size;
  double yaw;
};

RandomBox random_box(Rng& rng) {
  return {Eigen::Vector3d(rng.uniform(1.0, 3.0), rng.uniform(1.0, 3.0), rng.uniform(0.5, 1.5)),
          Eigen::Vector3d(rng.uniform(0.02, 1.2), rng.uniform(0.02, 1.2), rng.uniform(0.02, 1.0)),
          rng.uniform(-std::numbers::pi, std::numbers::pi)};
}

TEST(OccupancyGridCovering, EveryPointOfTheBoxLiesInAnOccupiedVoxelAndNoFarVoxelIsMarked) {
  Rng rng(11);
  for (int trial = 0; trial < 30; ++trial) {
    OccupancyGrid g(Eigen::Vector3d::Zero(), Eigen::Vector3d(4, 4, 2), 0.1);
    const RandomBox b = random_box(rng);
    g.add_box_covering(b.c, b.size, b.yaw);
    const double cy = std::cos(b.yaw), sy = std::sin(b.yaw);
    for (int i = 0; i < 2000; ++i) {  // points strictly inside the box
      const Eigen::Vector3d l(rng.uniform(-0.499, 0.499) * b.size.x(), rng.uniform(-0.499, 0.499) * b.size.y(),
                              rng.uniform(-0.499, 0.499) * b.size.z());
      const Eigen::Vector3d p = b.c + Eigen::Vector3d(cy * l.x() - sy * l.y(), sy * l.x() + cy * l.y(), l.z());
      ASSERT_TRUE(g.occupied_at(p)) << trial;
    }
    // A voxel whose centre is farther from the box than its half diagonal cannot overlap it.
    const double half_diag = 0.5 * std::sqrt(3.0) * 0.1;
    for (int k = 0; k < g.size().z(); ++k)
      for (int j = 0; j < g.size().y(); ++j)
        for (int i = 0; i < g.size().x(); ++i) {
          const Eigen::Vector3i idx(i, j, k);
          if (box_distance(b.c, b.size, b.yaw, g.center_of(idx)) > half_diag + 1e-9) {
            ASSERT_FALSE(g.occupied(idx)) << trial;
          }
        }
  }
}

TEST(OccupancyGridCovering, OccupiedDistanceMatchesBruteForceOverCubes) {
  Rng rng(12);
  OccupancyGrid g(Eigen::Vector3d::Zero(), Eigen::Vector3d(4, 4, 2), 0.1);
  for (int b = 0; b < 4; ++b) {
    const RandomBox box = random_box(rng);
    g.add_box_covering(box.c, box.size, box.yaw);
  }
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d p(rng.uniform(0.01, 3.99), rng.uniform(0.01, 3.99), rng.uniform(0.01, 1.99));
    double brute = std::min((p - g.min_m()).minCoeff(), (g.max_m() - p).minCoeff());
    for (int k = 0; k < g.size().z(); ++k)
      for (int j = 0; j < g.size().y(); ++j)
        for (int i = 0; i < g.size().x(); ++i) {
          if (!g.occupied({i, j, k})) continue;
          const Eigen::Vector3d lo = g.min_m() + Eigen::Vector3d(i, j, k) * 0.1;
          const Eigen::Vector3d gap = (lo - p).cwiseMax(p - lo - Eigen::Vector3d::Constant(0.1)).cwiseMax(0.0);
          brute = std::min(brute, gap.norm());
        }
    EXPECT_NEAR(g.occupied_distance(p, 10.0), brute, 1e-12) << trial;
    EXPECT_NEAR(g.occupied_distance(p, 0.25), std::min(brute, 0.25), 1e-12) << trial;
  }
}

// The soundness the planner's validation rests on: a certified clearance of at least c means
// the true distance to every box is at least c.
TEST(EsdfCertifiedDistance, NeverClaimsMoreClearanceThanTheBoxesLeave) {
  Rng rng(13);
  int near_checked = 0;
  // The declared world is not a whole number of voxels: the grid snaps up to 4.0 x 4.0 x 2.0
  // and must still certify against the declared walls (close_beyond).
  const Eigen::Vector3d declared(3.96, 3.93, 1.97);
  for (int trial = 0; trial < 10; ++trial) {
    OccupancyGrid g(Eigen::Vector3d::Zero(), declared, 0.1);
    g.close_beyond(declared);
    std::vector<RandomBox> boxes;
    for (int b = 0; b < 3; ++b) {
      boxes.push_back(random_box(rng));
      g.add_box_covering(boxes.back().c, boxes.back().size, boxes.back().yaw);
    }
    const Esdf esdf(g);
    for (int i = 0; i < 3000; ++i) {
      const Eigen::Vector3d p(rng.uniform(0.1, 3.9), rng.uniform(0.1, 3.9), rng.uniform(0.1, 1.9));
      double truth = std::min((p - g.min_m()).minCoeff(), (declared - p).minCoeff());
      for (const RandomBox& b : boxes) truth = std::min(truth, box_distance(b.c, b.size, b.yaw, p));
      for (const double needed : {0.1, 0.3, 0.5}) {
        const double cert = esdf.certified_distance(p, needed);
        if (cert >= needed) {
          ASSERT_GE(truth, needed) << "trial " << trial << " needed " << needed;
        }
        if (cert >= needed && truth < needed + esdf.error_bound_m()) ++near_checked;
      }
      EXPECT_LE(esdf.certified_distance(p, 0.3), esdf.distance(p) + 1e-12);
    }
  }
  EXPECT_GT(near_checked, 500);  // certificates given where the map alone could not tell
}

// ---- line of sight ------------------------------------------------------------------------

// A 10 x 10 x 4 m room at 0.1 m with a 0.3 m thick wall across x in [4.85, 5.15], y < 6.
OccupancyGrid room_with_wall() {
  OccupancyGrid grid(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(10, 10, 4), 0.1);
  grid.add_box_covering(Eigen::Vector3d(5.0, 3.0, 2.0), Eigen::Vector3d(0.3, 6.0, 4.0), 0.0);
  return grid;
}

TEST(GridLineOfSight, AWallHidesWhatIsBehindItAndNotWhatIsBesideIt) {
  const OccupancyGrid grid = room_with_wall();
  const GridLineOfSight los(&grid);
  EXPECT_DOUBLE_EQ(los.end_margin_m(), 0.2);
  const Eigen::Vector3d camera(2.0, 3.0, 1.5);
  EXPECT_FALSE(los.clear(camera, Eigen::Vector3d(8.0, 3.0, 1.5)));  // behind the wall
  EXPECT_FALSE(los.clear(camera, Eigen::Vector3d(8.0, 1.0, 2.5)));  // oblique, still through it
  EXPECT_TRUE(los.clear(camera, Eigen::Vector3d(8.0, 9.5, 1.5)));   // past the wall's end (y 6.25 at x = 5)
  EXPECT_TRUE(los.clear(camera, Eigen::Vector3d(3.5, 0.5, 0.5)));   // same side
  // Symmetric, and the same along every axis direction.
  EXPECT_FALSE(los.clear(Eigen::Vector3d(8.0, 3.0, 1.5), camera));
  EXPECT_TRUE(los.clear(Eigen::Vector3d(8.0, 9.5, 1.5), camera));
}

TEST(GridLineOfSight, AFeatureOnTheFacingSurfaceIsVisible) {
  const OccupancyGrid grid = room_with_wall();
  const GridLineOfSight los(&grid);
  Rng rng(11);
  for (int i = 0; i < 200; ++i) {
    // On the wall's near face (x = 4.85), seen from within 60 deg of its normal.
    const Eigen::Vector3d f(4.85, rng.uniform(0.5, 5.5), rng.uniform(0.5, 3.5));
    const double angle = rng.uniform(-1.0, 1.0), dist = rng.uniform(0.5, 4.0);
    const Eigen::Vector3d camera = f + dist * Eigen::Vector3d(-std::cos(angle), std::sin(angle), 0.0);
    if (!grid.inside_world(camera)) continue;
    EXPECT_TRUE(los.clear(camera, f)) << f.transpose() << " from " << camera.transpose();
    // The same point on the far face (x = 5.15) is hidden: the wall is between.
    EXPECT_FALSE(los.clear(camera, Eigen::Vector3d(5.15, f.y(), f.z())));
  }
}

TEST(GridLineOfSight, RoomWallsOccludeNothingInsideAndBadInputIsNeverClear) {
  const OccupancyGrid grid(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(10, 10, 4), 0.1);
  const GridLineOfSight los(&grid);
  EXPECT_TRUE(los.clear(Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(10.0, 9.0, 2.0)));  // a feature on a wall
  EXPECT_TRUE(los.clear(Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(1.1, 1.0, 1.0)));   // within the margin
  EXPECT_FALSE(los.clear(Eigen::Vector3d(-1, 1, 1), Eigen::Vector3d(2, 2, 2)));      // camera outside
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(los.clear(Eigen::Vector3d(nan, 1, 1), Eigen::Vector3d(2, 2, 2)));
  EXPECT_FALSE(los.clear(Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(2, nan, 2)));
  // A thin pillar: hidden only where the segment really crosses its voxels.
  OccupancyGrid pillar(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(10, 10, 4), 0.1);
  pillar.add_box_covering(Eigen::Vector3d(5.0, 5.0, 2.0), Eigen::Vector3d(0.2, 0.2, 4.0), 0.0);
  const GridLineOfSight pillar_los(&pillar);
  EXPECT_FALSE(pillar_los.clear(Eigen::Vector3d(2, 5, 1), Eigen::Vector3d(8, 5, 1)));
  EXPECT_TRUE(pillar_los.clear(Eigen::Vector3d(2, 5.5, 1), Eigen::Vector3d(8, 5.5, 1)));
}

}  // namespace
}  // namespace apace

// StratifiedSubset: bounded, spread-out feature subsets with weights that count every candidate.
// FeatureCloud: ball queries against brute force (radius, order, truncation), voxel
// down-sampling (one point per occupied voxel, deterministic), empty clouds, non-finite
// input, capacity and configuration errors, and no heap allocation while querying.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <vector>

#include "apace/core/rng.hpp"
#include "apace/features/feature_cloud.hpp"
#include "apace/features/stratified_subset.hpp"
#include "support/alloc_counter.hpp"

namespace apace {
namespace {

std::vector<Eigen::Vector3d> random_points(Rng& rng, int n, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < n; ++i) {
    pts.emplace_back(rng.uniform(lo.x(), hi.x()), rng.uniform(lo.y(), hi.y()), rng.uniform(lo.z(), hi.z()));
  }
  return pts;
}

std::vector<std::int32_t> brute_force(std::span<const Eigen::Vector3d> pts, const Eigen::Vector3d& c, double r) {
  std::vector<std::int32_t> ids;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if ((pts[i] - c).squaredNorm() <= r * r) ids.push_back(static_cast<std::int32_t>(i));
  }
  return ids;
}

std::vector<std::int32_t> query(const FeatureCloud& cloud, const Eigen::Vector3d& c, double r, std::size_t cap,
                                bool* truncated) {
  std::vector<std::int32_t> out(cap, -1);
  const std::size_t n = cloud.query_sphere(c, r, out, truncated);
  out.resize(n);
  return out;
}

TEST(FeatureCloud, SphereQueryMatchesBruteForceInIndexOrder) {
  Rng rng(11);
  for (const double cell : {0.3, 1.0, 4.0}) {
    const auto pts = random_points(rng, 3000, Eigen::Vector3d(-10, -5, 0), Eigen::Vector3d(10, 5, 4));
    FeatureCloudConfig cfg;
    cfg.cell_m = cell;
    auto cloud = FeatureCloud::build(pts, cfg);
    ASSERT_TRUE(cloud) << cloud.error().message;
    ASSERT_EQ(cloud->size(), pts.size());
    for (int trial = 0; trial < 200; ++trial) {
      // Centres inside, near and outside the cloud's box; radii from 0 to larger than the box.
      const Eigen::Vector3d c(rng.uniform(-14, 14), rng.uniform(-8, 8), rng.uniform(-3, 7));
      const double r = trial % 50 == 0 ? 40.0 : rng.uniform(0.0, 5.0);
      bool truncated = true;
      const auto got = query(*cloud, c, r, pts.size(), &truncated);
      EXPECT_FALSE(truncated);
      EXPECT_EQ(got, brute_force(cloud->points(), c, r)) << "cell " << cell << " trial " << trial;
    }
  }
}

TEST(FeatureCloud, PointsExactlyOnTheSphereAreIncluded) {
  // Integer lattice, integer centre and radius: distances are exact in double.
  std::vector<Eigen::Vector3d> pts;
  for (int x = -4; x <= 4; ++x)
    for (int y = -4; y <= 4; ++y)
      for (int z = -4; z <= 4; ++z) pts.emplace_back(x, y, z);
  for (const double cell : {0.5, 1.0, 3.0}) {
    FeatureCloudConfig cfg;
    cfg.cell_m = cell;
    auto cloud = FeatureCloud::build(pts, cfg);
    ASSERT_TRUE(cloud);
    for (const double r : {0.0, 1.0, 2.0, 3.0}) {
      const Eigen::Vector3d c(1, -1, 0);
      const auto got = query(*cloud, c, r, pts.size(), nullptr);
      EXPECT_EQ(got, brute_force(cloud->points(), c, r));
      EXPECT_GE(got.size(), r == 0.0 ? 1u : 7u) << "the centre and the axis points at distance r";
    }
  }
}

TEST(FeatureCloud, TruncationKeepsTheLowestIndices) {
  Rng rng(12);
  const auto pts = random_points(rng, 500, Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(5, 5, 5));
  auto cloud = FeatureCloud::build(pts, {});
  ASSERT_TRUE(cloud);
  const Eigen::Vector3d c(2.5, 2.5, 2.5);
  const auto all = brute_force(cloud->points(), c, 2.0);
  ASSERT_GT(all.size(), 40u);
  for (const std::size_t cap : {std::size_t{0}, std::size_t{1}, std::size_t{7}, all.size() - 1, all.size(),
                                all.size() + 5}) {
    bool truncated = false;
    const auto got = query(*cloud, c, 2.0, cap, &truncated);
    const std::size_t expect_n = std::min(cap, all.size());
    EXPECT_EQ(truncated, cap < all.size()) << cap;
    EXPECT_EQ(got, std::vector<std::int32_t>(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(expect_n)));
  }
}

TEST(FeatureCloud, InvalidQueriesMatchNothing) {
  Rng rng(13);
  const auto pts = random_points(rng, 50, Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1));
  auto cloud = FeatureCloud::build(pts, {});
  ASSERT_TRUE(cloud);
  std::array<std::int32_t, 64> out{};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(cloud->query_sphere(Eigen::Vector3d(0.5, 0.5, 0.5), -1.0, out), 0u);
  EXPECT_EQ(cloud->query_sphere(Eigen::Vector3d(0.5, 0.5, 0.5), nan, out), 0u);
  EXPECT_EQ(cloud->query_sphere(Eigen::Vector3d(0.5, 0.5, 0.5), inf, out), 0u);
  EXPECT_EQ(cloud->query_sphere(Eigen::Vector3d(nan, 0.5, 0.5), 1.0, out), 0u);
  EXPECT_EQ(cloud->query_sphere(Eigen::Vector3d(1e300, 0, 0), 1e3, out), 0u);
  EXPECT_EQ(cloud->query_sphere(Eigen::Vector3d(0.5, 0.5, 0.5), 1e300, out), 50u);
}

TEST(FeatureCloud, VoxelDownsamplingKeepsOnePointPerVoxelClosestToItsCentre) {
  Rng rng(14);
  const double voxel = 0.5;
  const auto pts = random_points(rng, 4000, Eigen::Vector3d(-3, -2, -1), Eigen::Vector3d(3, 2, 1));
  FeatureCloudConfig cfg;
  cfg.voxel_m = voxel;
  auto cloud = FeatureCloud::build(pts, cfg);
  ASSERT_TRUE(cloud) << cloud.error().message;

  using Key = std::array<long, 3>;
  const auto key_of = [&](const Eigen::Vector3d& p) {
    return Key{static_cast<long>(std::floor(p.x() / voxel)), static_cast<long>(std::floor(p.y() / voxel)),
               static_cast<long>(std::floor(p.z() / voxel))};
  };
  std::map<Key, std::size_t> best;  // voxel -> input index of the point closest to its centre
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Key k = key_of(pts[i]);
    const Eigen::Vector3d centre = (Eigen::Vector3d(static_cast<double>(k[0]), static_cast<double>(k[1]),
                                                    static_cast<double>(k[2])) +
                                    Eigen::Vector3d::Constant(0.5)) *
                                   voxel;
    auto it = best.find(k);
    if (it == best.end() || (pts[i] - centre).squaredNorm() < (pts[it->second] - centre).squaredNorm()) {
      best[k] = i;
    }
  }
  ASSERT_EQ(cloud->size(), best.size());
  EXPECT_EQ(cloud->merged_by_voxel(), pts.size() - best.size());
  std::vector<std::size_t> expected;
  for (const auto& [k, i] : best) expected.push_back(i);
  std::sort(expected.begin(), expected.end());  // kept points stay in input order
  for (std::size_t m = 0; m < expected.size(); ++m) EXPECT_EQ(cloud->points()[m], pts[expected[m]]);

  // Deterministic: the same input gives the same cloud, and a permuted input the same set.
  auto again = FeatureCloud::build(pts, cfg);
  ASSERT_TRUE(again);
  ASSERT_EQ(again->size(), cloud->size());
  for (std::size_t m = 0; m < cloud->size(); ++m) EXPECT_EQ(again->points()[m], cloud->points()[m]);
  std::vector<Eigen::Vector3d> reversed(pts.rbegin(), pts.rend());
  auto rev = FeatureCloud::build(reversed, cfg);
  ASSERT_TRUE(rev);
  ASSERT_EQ(rev->size(), cloud->size());
  const auto lex = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  };
  std::vector<Eigen::Vector3d> s1(cloud->points().begin(), cloud->points().end());
  std::vector<Eigen::Vector3d> s2(rev->points().begin(), rev->points().end());
  std::sort(s1.begin(), s1.end(), lex);
  std::sort(s2.begin(), s2.end(), lex);
  EXPECT_EQ(s1, s2);
}

TEST(FeatureCloud, VoxelTiesGoToTheLowestInputIndex) {
  // Two points mirror-symmetric about the centre (0.25, 0.25, 0.25) of voxel (0, 0, 0).
  const std::vector<Eigen::Vector3d> pts = {Eigen::Vector3d(0.3, 0.25, 0.25), Eigen::Vector3d(0.2, 0.25, 0.25),
                                            Eigen::Vector3d(1.1, 0.1, 0.1)};
  FeatureCloudConfig cfg;
  cfg.voxel_m = 0.5;
  auto cloud = FeatureCloud::build(pts, cfg);
  ASSERT_TRUE(cloud);
  ASSERT_EQ(cloud->size(), 2u);
  EXPECT_EQ(cloud->points()[0], pts[0]);
  EXPECT_EQ(cloud->points()[1], pts[2]);
  const std::vector<Eigen::Vector3d> swapped = {pts[1], pts[0], pts[2]};
  auto cloud2 = FeatureCloud::build(swapped, cfg);
  ASSERT_TRUE(cloud2);
  EXPECT_EQ(cloud2->points()[0], pts[1]);
}

TEST(FeatureCloud, EmptyCloudsAnswerEveryQueryWithNothing) {
  std::array<std::int32_t, 8> out{};
  bool truncated = true;
  const FeatureCloud empty_default;
  EXPECT_TRUE(empty_default.empty());
  EXPECT_EQ(empty_default.query_sphere(Eigen::Vector3d::Zero(), 100.0, out, &truncated), 0u);
  EXPECT_FALSE(truncated);
  auto built = FeatureCloud::build({}, {});
  ASSERT_TRUE(built);
  EXPECT_EQ(built->size(), 0u);
  EXPECT_EQ(built->query_sphere(Eigen::Vector3d::Zero(), 100.0, out), 0u);
  FeatureCloudConfig cfg;
  cfg.voxel_m = 0.5;
  auto built_ds = FeatureCloud::build({}, cfg);
  ASSERT_TRUE(built_ds);
  EXPECT_TRUE(built_ds->empty());
}

TEST(FeatureCloud, NonFinitePointsAreDroppedAndCounted) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<Eigen::Vector3d> pts = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(nan, 0, 0),
                                            Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(0, -inf, 0),
                                            Eigen::Vector3d(0, 0, nan)};
  for (const double voxel : {0.0, 0.25}) {
    FeatureCloudConfig cfg;
    cfg.voxel_m = voxel;
    auto cloud = FeatureCloud::build(pts, cfg);
    ASSERT_TRUE(cloud);
    EXPECT_EQ(cloud->size(), 2u);
    EXPECT_EQ(cloud->dropped_non_finite(), 3u);
    std::array<std::int32_t, 8> out{};
    EXPECT_EQ(cloud->query_sphere(Eigen::Vector3d::Zero(), 10.0, out), 2u);
  }
}

TEST(FeatureCloud, CapacityAndConfigurationErrors) {
  Rng rng(15);
  const auto pts = random_points(rng, 100, Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(10, 10, 10));
  FeatureCloudConfig cfg;
  cfg.max_points = 99;
  auto over = FeatureCloud::build(pts, cfg);
  ASSERT_FALSE(over);
  EXPECT_EQ(over.error().code, ErrorCode::kCapacityExceeded);
  cfg.voxel_m = 20.0;  // down-sampling first: everything in a handful of voxels
  EXPECT_TRUE(FeatureCloud::build(pts, cfg));

  FeatureCloudConfig bad;
  bad.voxel_m = -1.0;
  EXPECT_EQ(FeatureCloud::build(pts, bad).error().code, ErrorCode::kInvalidArgument);
  bad = {};
  bad.voxel_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(FeatureCloud::build(pts, bad).error().code, ErrorCode::kInvalidArgument);
  bad = {};
  bad.cell_m = 0.0;
  EXPECT_EQ(FeatureCloud::build(pts, bad).error().code, ErrorCode::kInvalidArgument);
  bad = {};
  bad.voxel_m = 1e-300;  // voxel keys would not be exact integers
  EXPECT_EQ(FeatureCloud::build(pts, bad).error().code, ErrorCode::kInvalidArgument);
}

TEST(FeatureCloud, HugeExtentEnlargesTheCellAndStaysExact) {
  Rng rng(16);
  auto pts = random_points(rng, 400, Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(3, 3, 3));
  pts.emplace_back(5e4, -5e4, 1e4);  // one far outlier
  FeatureCloudConfig cfg;
  cfg.cell_m = 0.1;
  auto cloud = FeatureCloud::build(pts, cfg);
  ASSERT_TRUE(cloud);
  EXPECT_GT(cloud->cell_m(), 0.1);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d c(rng.uniform(0, 3), rng.uniform(0, 3), rng.uniform(0, 3));
    EXPECT_EQ(query(*cloud, c, 1.0, pts.size(), nullptr), brute_force(cloud->points(), c, 1.0));
  }
  EXPECT_EQ(query(*cloud, pts.back(), 0.0, 4, nullptr), std::vector<std::int32_t>{400});
}

TEST(FeatureCloud, QueryAllocatesNothing) {
  Rng rng(17);
  const auto pts = random_points(rng, 2000, Eigen::Vector3d(-5, -5, 0), Eigen::Vector3d(5, 5, 3));
  auto cloud = FeatureCloud::build(pts, {});
  ASSERT_TRUE(cloud);
  std::vector<std::int32_t> out(64);
  std::size_t total = 0;
  bool truncated = false;
  const testing::AllocationCounter counter;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d c(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(0, 3));
    total += cloud->query_sphere(c, 1.5 + (i % 3), out, &truncated);  // some truncate
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_GT(total, 0u);
}

// ---- StratifiedSubset -------------------------------------------------------------------

std::vector<std::int32_t> all_ids(std::size_t n) {
  std::vector<std::int32_t> ids(n);
  for (std::size_t i = 0; i < n; ++i) ids[i] = static_cast<std::int32_t>(i);
  return ids;
}

TEST(StratifiedSubset, WithRoomForAllEveryCandidateIsKeptWithWeightOne) {
  Rng rng(3);
  const auto pts = random_points(rng, 50, Eigen::Vector3d(-3, -3, -1), Eigen::Vector3d(3, 3, 1));
  StratifiedSubset subset;
  ASSERT_TRUE(subset.configure(100));
  std::vector<std::int32_t> ids(64);
  std::vector<double> w(64);
  const auto cand = all_ids(pts.size());
  ASSERT_EQ(subset.select(pts, cand, Eigen::Vector3d::Zero(), ids, w), 50u);
  for (std::size_t k = 0; k < 50; ++k) {
    EXPECT_EQ(ids[k], static_cast<std::int32_t>(k));
    EXPECT_EQ(w[k], 1.0);
  }
}

TEST(StratifiedSubset, SpreadsOverDirectionsInsteadOfTakingTheLowestIndices) {
  // 1000 features in a tight cluster ahead, listed first, and 10 to the left: each inside
  // one direction cell (azimuth pi/8 and 5 pi/8, elevation about 14 deg, cell centres).
  Rng rng(4);
  const auto cluster = [&](int n, double azimuth) {
    const Eigen::Vector3d c = 3.5 * Eigen::Vector3d(std::cos(azimuth), std::sin(azimuth), 0.26);
    return random_points(rng, n, c - Eigen::Vector3d::Constant(0.1), c + Eigen::Vector3d::Constant(0.1));
  };
  auto pts = cluster(1000, M_PI / 8.0);
  const auto left = cluster(10, 5.0 * M_PI / 8.0);
  pts.insert(pts.end(), left.begin(), left.end());
  StratifiedSubset subset;
  ASSERT_TRUE(subset.configure(pts.size()));
  std::vector<std::int32_t> ids(20);
  std::vector<double> w(20);
  const auto cand = all_ids(pts.size());
  ASSERT_EQ(subset.select(pts, cand, Eigen::Vector3d::Zero(), ids, w), 20u);
  int from_left = 0, max_ahead = 0;
  double total = 0.0;
  for (std::size_t k = 0; k < 20; ++k) {
    if (k > 0) {
      EXPECT_LT(ids[k - 1], ids[k]);
    }
    total += w[k];
    if (ids[k] >= 1000) {
      ++from_left;
    } else {
      max_ahead = std::max(max_ahead, static_cast<int>(ids[k]));
    }
  }
  EXPECT_GE(from_left, 5);    // the sparse direction is represented...
  EXPECT_GT(max_ahead, 500);  // ...and the dense one by picks from all over, not its first ten
  EXPECT_NEAR(total, 1010.0, 1e-9);  // the weights count every candidate once
}

// Weighted subset sums estimate the full sum of a smooth per-feature quantity.
TEST(StratifiedSubset, WeightedSumsEstimateTheFullSum) {
  Rng rng(5);
  const auto pts = random_points(rng, 4000, Eigen::Vector3d(-5, -5, -2), Eigen::Vector3d(5, 5, 2));
  const auto value = [](const Eigen::Vector3d& p) { return 1.0 + std::sin(p.x()) * std::cos(0.5 * p.y()) + 0.1 * p.z(); };
  double full = 0.0;
  for (const auto& p : pts) full += value(p);
  StratifiedSubset subset;
  ASSERT_TRUE(subset.configure(pts.size()));
  std::vector<std::int32_t> ids(96);
  std::vector<double> w(96);
  const auto cand = all_ids(pts.size());
  const std::size_t n = subset.select(pts, cand, Eigen::Vector3d(0.5, -0.2, 0.1), ids, w);
  ASSERT_EQ(n, 96u);
  double estimate = 0.0, weights = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    estimate += w[k] * value(pts[static_cast<std::size_t>(ids[k])]);
    weights += w[k];
  }
  EXPECT_NEAR(weights, 4000.0, 1e-6);
  EXPECT_NEAR(estimate / full, 1.0, 0.1);  // 96 random picks would have a standard error of ~5 %
}

class EvenIdsOnly final : public StratifiedSubset::Predicate {
 public:
  bool keep(std::int32_t id) const noexcept override { return id % 2 == 0; }
};

TEST(StratifiedSubset, APredicateKeepsOnlyPassingCandidatesAndRescalesTheWeights) {
  Rng rng(6);
  const auto pts = random_points(rng, 2000, Eigen::Vector3d(-5, -5, -2), Eigen::Vector3d(5, 5, 2));
  StratifiedSubset subset;
  ASSERT_TRUE(subset.configure(pts.size()));
  std::vector<std::int32_t> ids(256);
  std::vector<double> w(256);
  const auto cand = all_ids(pts.size());
  const EvenIdsOnly even;
  const std::size_t n = subset.select(pts, cand, Eigen::Vector3d::Zero(), ids, w, &even);
  ASSERT_EQ(n, 256u);
  double weights = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    EXPECT_EQ(ids[k] % 2, 0);
    weights += w[k];
  }
  // Estimates the 1000 kept ones; the kept fraction is estimated from the voxels' first
  // picks, with a standard error of about 6 % here.
  EXPECT_NEAR(weights / 1000.0, 1.0, 0.2);
  EXPECT_LT(subset.tested(), 1000u);  // far fewer tests than candidates
}

TEST(StratifiedSubset, SelectAllocatesNothingAndIgnoresCandidatesBeyondCapacity) {
  Rng rng(7);
  const auto pts = random_points(rng, 300, Eigen::Vector3d(-5, -5, -2), Eigen::Vector3d(5, 5, 2));
  StratifiedSubset subset;
  ASSERT_TRUE(subset.configure(200));
  std::vector<std::int32_t> ids(32);
  std::vector<double> w(32);
  const auto cand = all_ids(pts.size());
  const EvenIdsOnly even;
  const testing::AllocationCounter counter;
  const std::size_t a = subset.select(pts, cand, Eigen::Vector3d::Zero(), ids, w);
  const std::size_t b = subset.select(pts, cand, Eigen::Vector3d(1, 1, 0), ids, w, &even);
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(a, 32u);
  EXPECT_EQ(b, 32u);
  EXPECT_EQ(subset.ignored(), 100u);
  for (std::size_t k = 0; k < b; ++k) EXPECT_LT(ids[k], 200);
}

TEST(StratifiedSubset, CoversTheWholeRegionWhateverItsDensity) {
  // A dense patch and a sparse rest: every 2 m block of the region keeps at least one pick.
  Rng rng(8);
  auto pts = random_points(rng, 3000, Eigen::Vector3d(-1, -1, -1), Eigen::Vector3d(1, 1, 1));
  const auto rest = random_points(rng, 300, Eigen::Vector3d(-4, -4, -4), Eigen::Vector3d(4, 4, 4));
  pts.insert(pts.end(), rest.begin(), rest.end());
  StratifiedSubset subset;
  ASSERT_TRUE(subset.configure(pts.size()));
  std::vector<std::int32_t> ids(256);
  std::vector<double> w(256);
  const auto cand = all_ids(pts.size());
  const std::size_t n = subset.select(pts, cand, Eigen::Vector3d::Zero(), ids, w);
  ASSERT_EQ(n, 256u);
  EXPECT_GE(subset.voxel_m(), 0.25);
  const auto block = [](const Eigen::Vector3d& p) {
    const Eigen::Vector3i b = ((p.array() + 4.0) / 2.0).floor().cast<int>().cwiseMin(3).cwiseMax(0);
    return b.x() + 4 * (b.y() + 4 * b.z());
  };
  std::array<int, 64> have{}, picked{};
  for (const auto& p : pts) ++have[static_cast<size_t>(block(p))];
  for (std::size_t k = 0; k < n; ++k) ++picked[static_cast<size_t>(block(pts[static_cast<size_t>(ids[k])]))];
  for (int b = 0; b < 64; ++b) {
    if (have[static_cast<size_t>(b)] >= 3) {
      EXPECT_GT(picked[static_cast<size_t>(b)], 0) << "block " << b;
    }
  }
  // The dense patch (91 % of the candidates) gets far fewer than 91 % of the picks.
  int dense = 0;
  for (std::size_t k = 0; k < n; ++k) dense += ids[k] < 3000;
  EXPECT_LT(dense, 160);
}

TEST(StratifiedSubset, RejectsABadVoxelEdge) {
  StratifiedSubset subset;
  EXPECT_FALSE(subset.configure(10, 0.0));
  EXPECT_FALSE(subset.configure(10, std::numeric_limits<double>::quiet_NaN()));
}

}  // namespace
}  // namespace apace

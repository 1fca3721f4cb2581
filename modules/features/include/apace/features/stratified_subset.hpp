#pragma once
// Bounded perception work: at most K of a knot pair's candidate features, spread over the
// space around the pair, with weights that make a weighted sum over the subset an estimate
// of the sum over all candidates.
//
// Strata: cubic voxels of edge v, the centre c (the pair's midpoint) in the middle of one. v
// starts at base_voxel_m; when more than K voxels hold candidates it jumps by sqrt(voxels /
// K) (features lie on surfaces) and then grows by 25 % steps until at most K voxels are
// occupied, so every occupied voxel is represented. Quotas: water-filling, so every occupied voxel gets a feature before
// any gets a second, and so on. Inside a voxel the candidates are ordered by distance from
// the voxel's centre (ties by id) and the picks are evenly strided along that order, at the
// middle of each stride: one pick is the feature of median distance. (The nearest one would
// be biased: where a surface crosses a voxel, the feature nearest the centre is the one
// nearest the flight path more often than not, and parallax grows steeply near the path.)
// Neighbouring features are nearly redundant for the perception terms (similar bearing and
// distance), so one per voxel with its voxel's count as weight loses little.
//
// Visibility: when a `keep` predicate is given, each voxel's quota of strided picks is
// tested; those fixed tests estimate its kept fraction f_c = kept / quota without bias.
// Budget left by rejected picks then goes round-robin to the voxels that kept something
// (their next candidates in order), so a predicate rejecting a whole region (a wall) does not
// shrink the subset. About K / (kept fraction) candidates are tested, not all of them.
//
// Weights: every kept pick of voxel c has weight n_c f_c / k_c, where n_c is the voxel's
// candidate count and k_c its kept picks, so a voxel's weights sum to n_c f_c: the estimated
// number of kept candidates in it. Without a predicate f_c = 1, and with K >= the candidates
// every weight is 1 and the subset is the whole set.
//
// configure() allocates for at most max_candidates candidates; select() never allocates.
#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "apace/core/error.hpp"

namespace apace {

class StratifiedSubset {
 public:
  // A per-candidate test (for example a line-of-sight check); true keeps the candidate.
  class Predicate {
   public:
    virtual ~Predicate() = default;
    virtual bool keep(std::int32_t id) const noexcept = 0;
  };

  // Errors: kInvalidArgument unless base_voxel_m is finite and > 0.
  Status configure(std::size_t max_candidates, double base_voxel_m = 0.25);
  std::size_t max_candidates() const noexcept { return order_.size(); }

  // Picks at most min(out_ids.size(), out_weights.size()) of `candidates` (ids into points,
  // at most max_candidates()) around `centre`. Writes the picked ids in increasing order with
  // their weights and returns how many. Candidates beyond max_candidates() are ignored
  // (counted in ignored()).
  std::size_t select(std::span<const Eigen::Vector3d> points, std::span<const std::int32_t> candidates,
                     const Eigen::Vector3d& centre, std::span<std::int32_t> out_ids, std::span<double> out_weights,
                     const Predicate* keep = nullptr) noexcept;

  // Of the last select(): the voxel edge used, candidates tested by the predicate, and
  // candidates ignored because they exceeded max_candidates().
  double voxel_m() const noexcept { return voxel_m_; }
  std::size_t tested() const noexcept { return tested_; }
  std::size_t ignored() const noexcept { return ignored_; }

 private:
  std::size_t assign_voxels(std::span<const Eigen::Vector3d> points, std::span<const std::int32_t> candidates,
                            const Eigen::Vector3d& centre, double voxel_m) noexcept;
  void bucket(std::span<const Eigen::Vector3d> points, std::span<const std::int32_t> candidates,
              const Eigen::Vector3d& centre) noexcept;
  void assign_quotas(std::size_t budget) noexcept;
  void pick(std::size_t budget, const Predicate* keep) noexcept;
  bool try_at(std::size_t cell, std::size_t pos, const Predicate* keep) noexcept;
  bool try_next(std::size_t cell, const Predicate* keep) noexcept;

  double base_voxel_m_ = 0.25;
  double voxel_m_ = 0.0;
  std::size_t cells_ = 0;                  // occupied voxels of the last select()
  std::vector<std::int64_t> table_keys_;   // open addressing: voxel key -> cell
  std::vector<std::int32_t> table_cells_;
  std::vector<std::int32_t> cell_;         // per candidate
  std::vector<std::int32_t> order_;        // candidates bucketed by cell, nearest its centre first
  std::vector<std::pair<double, std::int32_t>> keyed_;  // (squared distance to voxel centre, id)
  std::vector<std::uint8_t> tried_;        // per position in order_
  std::vector<std::pair<std::int32_t, std::int32_t>> picked_;  // (id, cell)
  std::size_t num_picked_ = 0;
  // Per cell (sized max_candidates + 1).
  std::vector<std::size_t> begin_, count_, quota_, tested_c_, kept_c_, first_kept_, cursor_;
  std::size_t tested_ = 0;
  std::size_t ignored_ = 0;
};

}  // namespace apace

#include "apace/features/stratified_subset.hpp"

#include <algorithm>
#include <cmath>

namespace apace {

namespace {

constexpr std::int64_t kEmpty = INT64_MIN;
constexpr double kCoordLimit = 1 << 20;  // voxel coordinates are clamped to +-2^20

constexpr int kMaxGrowths = 160;
constexpr double kGrowth = 1.25;  // fine steps: the cell count lands close below K

// Voxel coordinates of offset d from the centre; the centre lies in the middle of voxel 0.
Eigen::Vector3d voxel_coords(const Eigen::Vector3d& d, double voxel_m) noexcept {
  return (d / voxel_m).array().unaryExpr([](double x) { return std::floor(x + 0.5); }).matrix();
}

std::int64_t voxel_key(const Eigen::Vector3d& d, double voxel_m) noexcept {
  const Eigen::Vector3d v = voxel_coords(d, voxel_m);
  std::int64_t key = 0;
  for (int a = 0; a < 3; ++a) {
    const double c = std::clamp(v[a], -kCoordLimit, kCoordLimit - 1.0);
    key = (key << 21) | (static_cast<std::int64_t>(c + kCoordLimit) & ((1 << 21) - 1));
  }
  return key;
}

std::size_t hash_slot(std::int64_t key, std::size_t mask) noexcept {
  auto h = static_cast<std::uint64_t>(key) * 0x9E3779B97F4A7C15ull;
  return static_cast<std::size_t>(h >> 20) & mask;
}

}  // namespace

Status StratifiedSubset::configure(std::size_t max_candidates, double base_voxel_m) {
  if (!std::isfinite(base_voxel_m) || !(base_voxel_m > 0.0)) {
    return make_error(ErrorCode::kInvalidArgument, "stratified subset: base voxel must be finite and > 0");
  }
  base_voxel_m_ = base_voxel_m;
  std::size_t table = 16;
  while (table < 2 * max_candidates) table *= 2;
  table_keys_.assign(table, kEmpty);
  table_cells_.assign(table, 0);
  cell_.assign(max_candidates, 0);
  order_.assign(max_candidates, 0);
  keyed_.assign(max_candidates, {0.0, 0});
  tried_.assign(max_candidates, 0);
  picked_.assign(max_candidates, {0, 0});
  for (auto* v : {&begin_, &count_, &quota_, &tested_c_, &kept_c_, &first_kept_, &cursor_}) {
    v->assign(max_candidates + 1, 0);
  }
  return {};
}

// Numbers the occupied voxels of edge voxel_m 0, 1, ... in order of first appearance, writes
// each candidate's into cell_ and returns how many there are.
std::size_t StratifiedSubset::assign_voxels(std::span<const Eigen::Vector3d> points,
                                            std::span<const std::int32_t> candidates, const Eigen::Vector3d& centre,
                                            double voxel_m) noexcept {
  // A table of twice the candidates (a power of two) is enough; only that part is cleared.
  std::size_t used = 16;
  while (used < 2 * candidates.size()) used *= 2;
  used = std::min(used, table_keys_.size());
  std::fill(table_keys_.begin(), table_keys_.begin() + static_cast<std::ptrdiff_t>(used), kEmpty);
  const std::size_t mask = used - 1;
  std::size_t cells = 0;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    const std::int64_t key = voxel_key(points[static_cast<std::size_t>(candidates[i])] - centre, voxel_m);
    std::size_t s = hash_slot(key, mask);
    while (table_keys_[s] != kEmpty && table_keys_[s] != key) s = (s + 1) & mask;
    if (table_keys_[s] == kEmpty) {
      table_keys_[s] = key;
      table_cells_[s] = static_cast<std::int32_t>(cells++);
    }
    cell_[i] = table_cells_[s];
  }
  return cells;
}

// Counting sort of the candidates by cell, each cell's nearest its voxel centre first.
void StratifiedSubset::bucket(std::span<const Eigen::Vector3d> points, std::span<const std::int32_t> candidates,
                              const Eigen::Vector3d& centre) noexcept {
  std::fill(count_.begin(), count_.begin() + static_cast<std::ptrdiff_t>(cells_), 0);
  for (std::size_t i = 0; i < candidates.size(); ++i) ++count_[static_cast<std::size_t>(cell_[i])];
  begin_[0] = 0;
  for (std::size_t c = 0; c < cells_; ++c) begin_[c + 1] = begin_[c] + count_[c];
  std::copy(begin_.begin(), begin_.begin() + static_cast<std::ptrdiff_t>(cells_), cursor_.begin());
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    const std::int32_t id = candidates[i];
    const Eigen::Vector3d d = points[static_cast<std::size_t>(id)] - centre;
    const Eigen::Vector3d voxel_centre = voxel_coords(d, voxel_m_) * voxel_m_;
    keyed_[cursor_[static_cast<std::size_t>(cell_[i])]++] = {(d - voxel_centre).squaredNorm(), id};
  }
  for (std::size_t c = 0; c < cells_; ++c) {
    std::sort(keyed_.begin() + static_cast<std::ptrdiff_t>(begin_[c]),
              keyed_.begin() + static_cast<std::ptrdiff_t>(begin_[c + 1]));
  }
  for (std::size_t i = 0; i < candidates.size(); ++i) order_[i] = keyed_[i].second;
}

// Water-filling: one more pick per non-exhausted cell per round, in cell order.
void StratifiedSubset::assign_quotas(std::size_t budget) noexcept {
  std::fill(quota_.begin(), quota_.begin() + static_cast<std::ptrdiff_t>(cells_), 0);
  while (budget > 0) {
    bool any = false;
    for (std::size_t c = 0; c < cells_ && budget > 0; ++c) {
      if (quota_[c] < count_[c]) {
        ++quota_[c];
        --budget;
        any = true;
      }
    }
    if (!any) break;
  }
}

bool StratifiedSubset::try_at(std::size_t c, std::size_t pos, const Predicate* keep) noexcept {
  const std::size_t at = begin_[c] + pos;
  tried_[at] = 1;
  ++tested_c_[c];
  if (keep != nullptr && !keep->keep(order_[at])) return false;
  picked_[num_picked_++] = {order_[at], static_cast<std::int32_t>(c)};
  ++kept_c_[c];
  return true;
}

// Tests the next untested position of cell c; false when none is left.
bool StratifiedSubset::try_next(std::size_t c, const Predicate* keep) noexcept {
  while (cursor_[c] < count_[c] && tried_[begin_[c] + cursor_[c]] != 0) ++cursor_[c];
  if (cursor_[c] == count_[c]) return false;
  try_at(c, cursor_[c]++, keep);
  return true;
}

void StratifiedSubset::pick(std::size_t budget, const Predicate* keep) noexcept {
  // 1. Each cell's quota at evenly strided positions (distinct because count >= quota). These
  // fixed tests alone estimate the cell's kept fraction, first_kept / quota, without bias.
  for (std::size_t c = 0; c < cells_; ++c) {
    const double n = static_cast<double>(count_[c]), s = static_cast<double>(quota_[c]);
    for (std::size_t m = 0; m < quota_[c]; ++m) {
      try_at(c, static_cast<std::size_t>((static_cast<double>(m) + 0.5) * n / s), keep);
    }
    first_kept_[c] = kept_c_[c];
  }
  // 2. Budget left by rejected picks goes round-robin to the cells that kept something (a
  // cell that kept nothing is estimated hidden: more picks there would weigh nothing).
  for (bool progress = true; num_picked_ < budget && progress;) {
    progress = false;
    for (std::size_t c = 0; c < cells_ && num_picked_ < budget; ++c) {
      if (first_kept_[c] > 0) progress = try_next(c, keep) || progress;
    }
  }
}

std::size_t StratifiedSubset::select(std::span<const Eigen::Vector3d> points, std::span<const std::int32_t> candidates,
                                     const Eigen::Vector3d& centre, std::span<std::int32_t> out_ids,
                                     std::span<double> out_weights, const Predicate* keep) noexcept {
  const std::size_t n = std::min(candidates.size(), order_.size());
  ignored_ = candidates.size() - n;
  tested_ = 0;
  num_picked_ = 0;
  candidates = candidates.first(n);
  const std::size_t budget = std::min({n, out_ids.size(), out_weights.size()});
  if (budget == 0) return 0;
  voxel_m_ = base_voxel_m_;
  cells_ = assign_voxels(points, candidates, centre, voxel_m_);
  if (cells_ > budget) {
    // Features lie on surfaces, where the occupied voxels go as 1 / edge^2: jump to the edge
    // that would fit, then grow in fine steps until it does (each step is a hashing pass).
    voxel_m_ *= std::max(kGrowth, std::sqrt(static_cast<double>(cells_) / static_cast<double>(budget)));
    cells_ = assign_voxels(points, candidates, centre, voxel_m_);
  }
  for (int growth = 0; cells_ > budget && growth < kMaxGrowths; ++growth) {
    voxel_m_ *= kGrowth;
    cells_ = assign_voxels(points, candidates, centre, voxel_m_);
  }
  bucket(points, candidates, centre);
  assign_quotas(budget);
  for (auto* v : {&tested_c_, &kept_c_, &cursor_}) std::fill(v->begin(), v->begin() + static_cast<std::ptrdiff_t>(cells_), 0);
  pick(budget, keep);
  std::fill(tried_.begin(), tried_.begin() + static_cast<std::ptrdiff_t>(n), 0);
  if (keep != nullptr) {
    for (std::size_t c = 0; c < cells_; ++c) tested_ += tested_c_[c];
  }
  std::sort(picked_.begin(), picked_.begin() + static_cast<std::ptrdiff_t>(num_picked_));
  for (std::size_t k = 0; k < num_picked_; ++k) {
    const auto c = static_cast<std::size_t>(picked_[k].second);
    out_ids[k] = picked_[k].first;
    out_weights[k] = static_cast<double>(count_[c]) * static_cast<double>(first_kept_[c]) /
                     (static_cast<double>(quota_[c]) * static_cast<double>(kept_c_[c]));
  }
  return num_picked_;
}

}  // namespace apace

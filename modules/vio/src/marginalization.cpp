// Schur-complement marginalization of Ceres residual blocks (see marginalization.hpp).
#include "apace/vio/marginalization.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <unordered_map>
#include <utility>

namespace apace {
namespace {

using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

Unexpected<Error> invalid(const std::string& what) {
  return make_error(ErrorCode::kInvalidArgument, "marginalization: " + what);
}

using MatrixMap = Eigen::Map<Eigen::MatrixXd>;
using VectorMap = Eigen::Map<Eigen::VectorXd>;

// Eigen-aligned, so that vectorized reductions over maps of it sum in the same order on every
// run (an unaligned start shifts Eigen's peeling).
using Buffer = std::vector<double, Eigen::aligned_allocator<double>>;

// Buffers of one term reused across a linearization's terms: no allocation per term once they
// have grown to the largest one.
struct TermScratch {
  std::vector<int> ids, column;
  std::vector<const double*> parameters;
  std::vector<double*> jacobians;
  Buffer ambient, plus, r, J, JtJ, Jtr;
};

double* sized(Buffer* v, std::size_t n) {
  if (v->size() < n) v->resize(n);
  return v->data();
}

// Ceres's robust-loss correction (Triggs et al., clamped where rho'' <= 0): scales the
// residual and the Jacobian so that the plain normal equations of the corrected term are the
// loss's Gauss-Newton approximation at this residual.
void robustify(const ceres::LossFunction& loss, VectorMap r, MatrixMap J, double* cost) {
  const double s = r.squaredNorm();
  double rho[3];
  loss.Evaluate(s, rho);
  *cost += 0.5 * rho[0];
  const double sqrt_rho1 = std::sqrt(std::max(rho[1], 0.0));
  double scale = sqrt_rho1, alpha_by_s = 0.0;
  if (s > 0.0 && rho[2] > 0.0 && rho[1] > 0.0) {
    const double alpha = 1.0 - std::sqrt(1.0 + 2.0 * s * rho[2] / rho[1]);
    scale = sqrt_rho1 / (1.0 - alpha);
    alpha_by_s = alpha / s;
  }
  if (alpha_by_s != 0.0) J -= alpha_by_s * r * (r.transpose() * J);
  J *= sqrt_rho1;
  r *= scale;
}

// Where each block's rows go: the kept blocks densely in list order (the reduced system),
// each marginalized block within its group, constant blocks nowhere.
struct Layout {
  std::vector<int> tangent;                // per block, 0 when constant
  std::vector<int> kept_row;               // per block: first row in the reduced system, -1 unless kept
  std::vector<int> group;                  // per block: its group, -1 unless marginalized
  std::vector<int> group_row;              // per block: first row within its group
  std::vector<std::vector<int>> term_ids;  // per term: its blocks
  int kept_dim = 0;
};

// A group of marginalized blocks that share terms, and what it couples to.
struct Group {
  std::vector<int> neighbours;     // kept blocks sharing a term with the group, sorted
  std::vector<int> neighbour_row;  // their first rows in H_km
  Eigen::MatrixXd H_mm, H_km;
  Eigen::VectorXd b_m;
  int dim = 0;
};

bool marginalized(const LinearBlock& b, int tangent) { return b.role == BlockRole::kMarginalize && tangent > 0; }

// Residual (w->r) and tangent-space Jacobian (w->J, m x columns, non-constant blocks side by
// side in the term's order) of one term.
Status evaluate_term(const LinearTerm& t, const std::vector<LinearBlock>& blocks, const std::vector<int>& ids,
                     const Layout& layout, int columns, TermScratch* w) {
  const std::size_t k = ids.size();
  const int m = t.cost->num_residuals();
  std::size_t ambient = 0;
  for (int id : ids) ambient += layout.tangent[id] == 0 ? 0 : static_cast<std::size_t>(m * blocks[id].size);
  double* a = sized(&w->ambient, ambient);
  w->jacobians.assign(k, nullptr);
  w->parameters.assign(t.blocks.begin(), t.blocks.end());
  for (std::size_t i = 0, at = 0; i < k; ++i) {
    if (layout.tangent[ids[i]] == 0) continue;
    w->jacobians[i] = a + at;
    at += static_cast<std::size_t>(m * blocks[ids[i]].size);
  }
  double* r = sized(&w->r, static_cast<std::size_t>(m));
  if (!t.cost->Evaluate(w->parameters.data(), r, w->jacobians.data()) || !VectorMap(r, m).allFinite()) {
    return make_error(ErrorCode::kOptimizerFailed, "marginalization: a term could not be evaluated");
  }
  MatrixMap J(sized(&w->J, static_cast<std::size_t>(m * columns)), m, columns);
  for (std::size_t i = 0, column = 0; i < k; ++i) {
    const LinearBlock& b = blocks[ids[i]];
    const int tangent = layout.tangent[ids[i]];
    if (tangent == 0) continue;
    const Eigen::Map<const RowMajor> ambient_i(w->jacobians[i], m, b.size);
    const auto c = static_cast<Eigen::Index>(column);
    column += static_cast<std::size_t>(tangent);
    if (!b.manifold) {
      J.middleCols(c, tangent) = ambient_i;
      continue;
    }
    Eigen::Map<RowMajor> plus(sized(&w->plus, static_cast<std::size_t>(b.size * tangent)), b.size, tangent);
    if (!b.manifold->PlusJacobian(b.values, plus.data())) {
      return make_error(ErrorCode::kOptimizerFailed, "marginalization: a manifold's PlusJacobian failed");
    }
    J.middleCols(c, tangent).noalias() = ambient_i.lazyProduct(plus);
  }
  if (!J.allFinite()) return make_error(ErrorCode::kOptimizerFailed, "marginalization: a non-finite Jacobian");
  return {};
}

int neighbour_row(const Group& g, int block) {
  const auto it = std::lower_bound(g.neighbours.begin(), g.neighbours.end(), block);
  return g.neighbour_row[static_cast<std::size_t>(it - g.neighbours.begin())];
}

// One term's J^T J and J^T r into the reduced system (kept x kept), its groups' H_mm and
// b_m, and H_km (only kept rows: H_mk is its transpose).
Status add_term(const LinearTerm& t, const std::vector<LinearBlock>& blocks, const std::vector<int>& ids,
                const Layout& layout, ReducedSystem* red, std::vector<Group>* groups, TermScratch* w) {
  std::vector<int>& column = w->column;
  column.clear();
  int columns = 0;
  for (int id : ids) {
    column.push_back(columns);
    columns += layout.tangent[id];
  }
  if (auto s = evaluate_term(t, blocks, ids, layout, columns, w); !s) return s;
  const int m = t.cost->num_residuals();
  VectorMap r(w->r.data(), m);
  MatrixMap J(w->J.data(), m, columns);
  if (t.loss != nullptr) {
    robustify(*t.loss, r, J, &red->cost);
  } else {
    red->cost += 0.5 * r.squaredNorm();
  }
  if (columns == 0) return {};
  MatrixMap JtJ(sized(&w->JtJ, static_cast<std::size_t>(columns * columns)), columns, columns);
  VectorMap Jtr(sized(&w->Jtr, static_cast<std::size_t>(columns)), columns);
  if (columns <= 16) {  // a reprojection-sized term: GEMM's dispatch costs more than the product
    JtJ.noalias() = J.transpose().lazyProduct(J);
  } else {  // a prior: half the flops
    JtJ.setZero();
    JtJ.selfadjointView<Eigen::Lower>().rankUpdate(J.transpose());
    JtJ.triangularView<Eigen::StrictlyUpper>() = JtJ.transpose();
  }
  Jtr.noalias() = J.transpose() * r;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const int bi = ids[i], ti = layout.tangent[bi];
    if (ti == 0) continue;
    Group* gi = layout.group[bi] >= 0 ? &(*groups)[layout.group[bi]] : nullptr;
    (gi ? gi->b_m.segment(layout.group_row[bi], ti) : red->b.segment(layout.kept_row[bi], ti)) += Jtr.segment(column[i], ti);
    for (std::size_t j = 0; j < ids.size(); ++j) {
      const int bj = ids[j], tj = layout.tangent[bj];
      if (tj == 0) continue;
      const auto block = JtJ.block(column[i], column[j], ti, tj);
      const bool mj = layout.group[bj] >= 0;
      if (!gi && !mj) red->H.block(layout.kept_row[bi], layout.kept_row[bj], ti, tj) += block;
      if (gi && mj) gi->H_mm.block(layout.group_row[bi], layout.group_row[bj], ti, tj) += block;
      if (!gi && mj) {
        Group& g = (*groups)[layout.group[bj]];
        g.H_km.block(neighbour_row(g, bi), layout.group_row[bj], ti, tj) += block;
      }
    }
  }
  return {};
}

// (H)^+ of a symmetric positive semi-definite block, eigenvalues at or below the floor dropped.
template <typename Matrix>
Eigen::MatrixXd robust_inverse_of(const Matrix& H, double relative_floor, int* dropped) {
  const Eigen::SelfAdjointEigenSolver<Matrix> eig(H);
  const auto& l = eig.eigenvalues();
  const double floor = relative_floor * std::max(l.maxCoeff(), 0.0);
  Eigen::VectorXd inv(l.size());
  for (Eigen::Index i = 0; i < l.size(); ++i) {
    const bool keep = l[i] > floor && l[i] > 0.0;
    inv[i] = keep ? 1.0 / l[i] : 0.0;
    if (!keep) ++*dropped;
  }
  return eig.eigenvectors() * inv.asDiagonal() * eig.eigenvectors().transpose();
}

Eigen::MatrixXd robust_inverse(const Eigen::MatrixXd& H, double relative_floor, int* dropped) {
  // A lone landmark: the fixed-size solver is several times faster.
  if (H.rows() == 3) return robust_inverse_of(Eigen::Matrix3d(H), relative_floor, dropped);
  return robust_inverse_of(H, relative_floor, dropped);
}

// J, r0 with J^T J = H and J^T r0 = b from a pivoted LDL^T (H = P^T L D L^T P, so J = D^1/2 L^T P
// over the pivots above the floor and r0 = D^-1/2 L^-1 P b): O(n^3 / 3), a tenth of an
// eigen-decomposition, for the hundreds of dimensions a landmark prior has. False when H has
// no pivot above the floor.
bool square_root_information(const Eigen::MatrixXd& H, const Eigen::VectorXd& b, double relative_floor,
                             Eigen::MatrixXd* J, Eigen::VectorXd* r0) {
  // Not info(): Eigen flags a pivot that follows an exactly zero one, which a semi-definite H
  // has; pivots come largest first, so those below the floor are last and their rows dropped.
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(H);
  const Eigen::VectorXd D = ldlt.vectorD();
  if (!D.allFinite()) return false;
  const double floor = relative_floor * std::max(D.maxCoeff(), 0.0);
  Eigen::VectorXd y = ldlt.transpositionsP() * b;
  ldlt.matrixL().solveInPlace(y);
  const Eigen::MatrixXd LtP = (ldlt.transpositionsP().transpose() * Eigen::MatrixXd(ldlt.matrixL())).transpose();
  std::vector<Eigen::Index> rows;
  for (Eigen::Index i = 0; i < D.size(); ++i)
    if (D[i] > floor && D[i] > 0.0) rows.push_back(i);
  if (rows.empty()) return false;
  J->resize(static_cast<Eigen::Index>(rows.size()), H.cols());
  r0->resize(static_cast<Eigen::Index>(rows.size()));
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const double s = std::sqrt(D[rows[k]]);
    J->row(static_cast<Eigen::Index>(k)) = s * LtP.row(rows[k]);
    (*r0)[static_cast<Eigen::Index>(k)] = y[rows[k]] / s;
  }
  return J->allFinite() && r0->allFinite();
}

// d Minus(Plus(x, delta), x0) / d delta at delta = 0 by central differences: the identity at
// x = x0, the manifold's curvature elsewhere (the inverse right Jacobian on rotations).
bool minus_derivative(const ceres::Manifold& m, const double* x, const double* x0, Eigen::MatrixXd* D) {
  constexpr double kStep = 1e-5;
  const int t = m.TangentSize();
  Eigen::VectorXd delta = Eigen::VectorXd::Zero(t), moved(m.AmbientSize()), plus(t), minus(t);
  D->resize(t, t);
  for (int j = 0; j < t; ++j) {
    delta[j] = kStep;
    if (!m.Plus(x, delta.data(), moved.data()) || !m.Minus(moved.data(), x0, plus.data())) return false;
    delta[j] = -kStep;
    if (!m.Plus(x, delta.data(), moved.data()) || !m.Minus(moved.data(), x0, minus.data())) return false;
    delta[j] = 0.0;
    D->col(j) = (plus - minus) / (2.0 * kStep);
  }
  return true;
}

// Tangent sizes, the kept blocks' rows and each term's blocks; fails on malformed input.
Status index_terms(const std::vector<LinearTerm>& terms, const std::vector<LinearBlock>& blocks, Layout* layout) {
  std::unordered_map<const double*, int> index;
  index.reserve(blocks.size());
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    const LinearBlock& b = blocks[i];
    if (b.values == nullptr || b.size <= 0) return invalid("a block without values");
    if (b.manifold && b.manifold->AmbientSize() != b.size) return invalid("a manifold of the wrong size");
    if (!index.emplace(b.values, static_cast<int>(i)).second) return invalid("a block listed twice");
    const int tangent = b.role == BlockRole::kConstant ? 0 : (b.manifold ? b.manifold->TangentSize() : b.size);
    const bool kept = b.role == BlockRole::kKeep && tangent > 0;
    layout->tangent.push_back(tangent);
    layout->kept_row.push_back(kept ? layout->kept_dim : -1);
    if (kept) layout->kept_dim += tangent;
  }
  for (const LinearTerm& t : terms) {
    if (t.cost == nullptr) return invalid("a term without a cost");
    const std::vector<int32_t>& sizes = t.cost->parameter_block_sizes();
    if (sizes.size() != t.blocks.size()) return invalid("a term's blocks do not match its cost");
    std::vector<int> ids;
    for (std::size_t i = 0; i < t.blocks.size(); ++i) {
      const auto it = index.find(t.blocks[i]);
      if (it == index.end()) return invalid("a term's block is not in the block list");
      if (blocks[it->second].size != sizes[i]) return invalid("a term's block has the wrong size");
      if (std::find(ids.begin(), ids.end(), it->second) != ids.end()) return invalid("a block twice in one term");
      ids.push_back(it->second);
    }
    layout->term_ids.push_back(std::move(ids));
  }
  return {};
}

// Groups of marginalized blocks that share terms (union-find, numbered in the order of their
// first block), each block's rows within its group, and the kept blocks each group couples to.
void build_groups(const std::vector<LinearBlock>& blocks, Layout* layout, std::vector<Group>* groups) {
  const int n = static_cast<int>(blocks.size());
  std::vector<int> parent(static_cast<std::size_t>(n));
  std::iota(parent.begin(), parent.end(), 0);
  const auto root = [&](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (const std::vector<int>& ids : layout->term_ids) {
    int first = -1;
    for (int id : ids) {
      if (!marginalized(blocks[id], layout->tangent[id])) continue;
      if (first < 0) first = id;
      const int a = root(first), b = root(id);
      parent[std::max(a, b)] = std::min(a, b);
    }
  }
  layout->group.assign(static_cast<std::size_t>(n), -1);
  layout->group_row.assign(static_cast<std::size_t>(n), 0);
  std::vector<int> group_of_root(static_cast<std::size_t>(n), -1);
  for (int i = 0; i < n; ++i) {
    if (!marginalized(blocks[i], layout->tangent[i])) continue;
    int& g = group_of_root[root(i)];
    if (g < 0) {
      g = static_cast<int>(groups->size());
      groups->emplace_back();
    }
    layout->group[i] = g;
    layout->group_row[i] = (*groups)[g].dim;
    (*groups)[g].dim += layout->tangent[i];
  }
  for (const std::vector<int>& ids : layout->term_ids)
    for (int a : ids)
      if (layout->group[a] >= 0)
        for (int k : ids)
          if (layout->kept_row[k] >= 0) (*groups)[layout->group[a]].neighbours.push_back(k);
  for (Group& g : *groups) {
    std::sort(g.neighbours.begin(), g.neighbours.end());
    g.neighbours.erase(std::unique(g.neighbours.begin(), g.neighbours.end()), g.neighbours.end());
    int rows = 0;
    for (int k : g.neighbours) {
      g.neighbour_row.push_back(rows);
      rows += layout->tangent[k];
    }
    g.H_mm = Eigen::MatrixXd::Zero(g.dim, g.dim);
    g.H_km = Eigen::MatrixXd::Zero(rows, g.dim);
    g.b_m = Eigen::VectorXd::Zero(g.dim);
  }
}

Status lay_out(const std::vector<LinearTerm>& terms, const std::vector<LinearBlock>& blocks, Layout* layout,
               std::vector<Group>* groups) {
  if (auto s = index_terms(terms, blocks, layout); !s) return s;
  build_groups(blocks, layout, groups);
  return {};
}

}  // namespace

Result<ReducedSystem> reduce(const std::vector<LinearTerm>& terms, const std::vector<LinearBlock>& blocks,
                             double relative_floor) {
  Layout layout;
  std::vector<Group> groups;
  if (auto s = lay_out(terms, blocks, &layout, &groups); !s) return make_error(s.error().code, s.error().message);
  ReducedSystem red;
  for (int i = 0; i < static_cast<int>(blocks.size()); ++i) {
    if (layout.kept_row[i] < 0) continue;
    red.blocks.push_back(i);
    red.offset.push_back(layout.kept_row[i]);
  }
  red.H = Eigen::MatrixXd::Zero(layout.kept_dim, layout.kept_dim);
  red.b = Eigen::VectorXd::Zero(layout.kept_dim);
  TermScratch scratch;
  for (std::size_t t = 0; t < terms.size(); ++t) {
    if (auto s = add_term(terms[t], blocks, layout.term_ids[t], layout, &red, &groups, &scratch); !s) {
      return make_error(s.error().code, s.error().message);
    }
  }
  for (const Group& g : groups) {
    const Eigen::MatrixXd inv = robust_inverse(g.H_mm, relative_floor, &red.dropped);
    if (g.neighbours.empty()) continue;
    std::vector<int> rows;
    for (int k : g.neighbours)
      for (int d = 0; d < layout.tangent[k]; ++d) rows.push_back(layout.kept_row[k] + d);
    const Eigen::MatrixXd W = g.H_km * inv;
    red.H(rows, rows) -= W * g.H_km.transpose();
    red.b(rows) -= W * g.b_m;
  }
  red.H = 0.5 * (red.H + red.H.transpose()).eval();
  return red;
}

Result<Marginalization> marginalize(const std::vector<LinearTerm>& terms, const std::vector<LinearBlock>& blocks,
                                    double relative_floor) {
  auto reduced = reduce(terms, blocks, relative_floor);
  if (!reduced) return make_error(reduced.error().code, reduced.error().message);
  const ReducedSystem& red = *reduced;
  const auto no_information = [] {
    return make_error(ErrorCode::kOptimizerFailed, "marginalization: no information on the kept blocks");
  };
  if (red.blocks.empty() || !red.H.allFinite() || !red.b.allFinite()) return no_information();
  Eigen::MatrixXd J;
  Eigen::VectorXd r0;
  if (!square_root_information(red.H, red.b, relative_floor, &J, &r0)) return no_information();
  Marginalization out;
  std::vector<MarginalPrior::Block> prior_blocks;
  for (int i : red.blocks) {
    const LinearBlock& b = blocks[i];
    const int tangent = b.manifold ? b.manifold->TangentSize() : b.size;
    prior_blocks.push_back({b.size, tangent, b.manifold, Eigen::Map<const Eigen::VectorXd>(b.values, b.size)});
    out.blocks.push_back(b.values);
  }
  out.rank = static_cast<int>(J.rows());
  out.dropped = red.dropped;
  out.prior = std::make_unique<MarginalPrior>(std::move(prior_blocks), std::move(J), std::move(r0));
  return out;
}

MarginalPrior::MarginalPrior(std::vector<Block> blocks, Eigen::MatrixXd J, Eigen::VectorXd r0) {
  auto data = std::make_shared<Data>();
  int offset = 0;
  for (const Block& b : blocks) {
    data->offset.push_back(offset);
    offset += b.tangent;
  }
  data->blocks = std::move(blocks);
  data->J = std::move(J);
  data->r0 = std::move(r0);
  data_ = std::move(data);
  set_num_residuals(static_cast<int>(data_->J.rows()));
  for (const Block& b : data_->blocks) mutable_parameter_block_sizes()->push_back(b.size);
}

MarginalPrior::MarginalPrior(std::shared_ptr<const Data> data) : data_(std::move(data)) {
  set_num_residuals(static_cast<int>(data_->J.rows()));
  for (const Block& b : data_->blocks) mutable_parameter_block_sizes()->push_back(b.size);
}

std::unique_ptr<MarginalPrior> MarginalPrior::clone() const {
  return std::unique_ptr<MarginalPrior>(new MarginalPrior(data_));
}

bool MarginalPrior::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const Data& d = *data_;
  Eigen::VectorXd dx(d.J.cols());
  for (std::size_t i = 0; i < d.blocks.size(); ++i) {
    const Block& b = d.blocks[i];
    if (b.manifold) {
      if (!b.manifold->Minus(parameters[i], b.x0.data(), dx.data() + d.offset[i])) return false;
    } else {
      dx.segment(d.offset[i], b.tangent) = Eigen::Map<const Eigen::VectorXd>(parameters[i], b.size) - b.x0;
    }
  }
  Eigen::Map<Eigen::VectorXd>(residuals, d.J.rows()) = d.r0 + d.J * dx;
  if (jacobians == nullptr) return true;
  for (std::size_t i = 0; i < d.blocks.size(); ++i) {
    if (jacobians[i] == nullptr) continue;
    const Block& b = d.blocks[i];
    Eigen::Map<RowMajor> out(jacobians[i], d.J.rows(), b.size);
    if (!b.manifold) {
      out = d.J.middleCols(d.offset[i], b.tangent);
      continue;
    }
    // Ceres only uses the ambient Jacobian times PlusJacobian(x); MinusJacobian(x) is its
    // left inverse, so (tangent Jacobian) * MinusJacobian(x) is an ambient one that gives it.
    Eigen::MatrixXd D;
    RowMajor minus_jacobian(b.tangent, b.size);
    if (!minus_derivative(*b.manifold, parameters[i], b.x0.data(), &D) ||
        !b.manifold->MinusJacobian(parameters[i], minus_jacobian.data())) {
      return false;
    }
    out = d.J.middleCols(d.offset[i], b.tangent) * D * minus_jacobian;
  }
  return true;
}

}  // namespace apace

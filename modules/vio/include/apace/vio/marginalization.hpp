#pragma once
// Schur-complement marginalization of Ceres residual blocks, for the VIO's back end and any
// other Ceres problem: the blocks' normal equations at their current values over the tangent
// spaces of their manifolds with the marginalized blocks eliminated (reduce), and that
// reduced system as a prior cost for the next problem (marginalize -> MarginalPrior).
//
// The prior's residual is r = r0 + J (x [-] x0), J and r0 the square-root information factor
// of the reduced system (J^T J = H*, J^T r0 = b*), x0 the kept blocks' values at the
// linearization and [-] their manifold's Minus (subtraction for Euclidean blocks), so that it
// agrees with the Plus that Ceres applies. Its Jacobians are ambient (what Ceres expects).
//
// H_mm is inverted per group of marginalized blocks that share terms (a landmark coupled to
// nothing but poses is a 3x3 group), by eigen-decomposition with eigenvalues at or below
// relative_floor times the group's largest dropped: directions the terms do not observe carry
// no information into the prior instead of an arbitrary one. The prior's factor comes from a
// pivoted LDL^T of H* (a tenth of an eigen-decomposition's cost at hundreds of dimensions),
// pivots under the same relative floor dropped; J has one row per direction kept.
#include <ceres/cost_function.h>
#include <ceres/loss_function.h>
#include <ceres/manifold.h>

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "apace/core/error.hpp"

namespace apace {

enum class BlockRole {
  kKeep,         // estimated, stays in the problem (the prior's parameters)
  kMarginalize,  // estimated, eliminated into the prior
  kConstant,     // held at its value (no tangent columns); its information is conditioned on
};

struct LinearBlock {
  double* values = nullptr;  // ambient values; the block's identity, as in ceres::Problem
  int size = 0;              // ambient size
  std::shared_ptr<const ceres::Manifold> manifold;  // nullptr: Euclidean
  BlockRole role = BlockRole::kKeep;
};

struct LinearTerm {
  const ceres::CostFunction* cost = nullptr;  // not owned
  const ceres::LossFunction* loss = nullptr;  // not owned; nullptr: squared loss
  std::vector<double*> blocks;                // the cost's parameter blocks, each one of the LinearBlocks
};

// The terms' normal equations at the blocks' current values, over the tangent spaces of the
// non-constant blocks (H = sum J^T J, b = sum J^T r, Ceres's robust-loss correction applied at
// the current residual), with the marginalized blocks eliminated: H* = H_kk - H_km H_mm^+ H_mk,
// b* = b_k - H_km H_mm^+ b_m over the kept blocks. H is assembled per group of marginalized
// blocks (and densely over the kept ones only), so eliminating hundreds of landmarks costs
// about one evaluation of their terms.
struct ReducedSystem {
  std::vector<int> blocks;  // the kept blocks (indices into the block list), in list order
  std::vector<int> offset;  // their first rows in H
  Eigen::MatrixXd H;
  Eigen::VectorXd b;
  double cost = 0.0;  // sum of rho(|r|^2) / 2 over the terms, as Ceres reports it
  int dropped = 0;    // directions of H_mm dropped under the floor
};

inline constexpr double kDefaultRelativeFloor = 1e-10;

// Fails (kInvalidArgument) on malformed input, (kOptimizerFailed) when a cost cannot be
// evaluated or a Jacobian is not finite.
Result<ReducedSystem> reduce(const std::vector<LinearTerm>& terms, const std::vector<LinearBlock>& blocks,
                             double relative_floor = kDefaultRelativeFloor);

// r = r0 + J (x [-] x0); immutable, copies (clone) share the factor.
class MarginalPrior final : public ceres::CostFunction {
 public:
  struct Block {
    int size = 0;     // ambient
    int tangent = 0;
    std::shared_ptr<const ceres::Manifold> manifold;  // nullptr: Euclidean
    Eigen::VectorXd x0;                                // ambient value at the linearization
  };
  MarginalPrior(std::vector<Block> blocks, Eigen::MatrixXd J, Eigen::VectorXd r0);

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  // A second cost function over the same factor (a ceres::Problem owns what it is given).
  std::unique_ptr<MarginalPrior> clone() const;

  const Eigen::MatrixXd& J() const noexcept { return data_->J; }
  const Eigen::VectorXd& r0() const noexcept { return data_->r0; }
  const std::vector<Block>& blocks() const noexcept { return data_->blocks; }

 private:
  struct Data {
    std::vector<Block> blocks;
    std::vector<int> offset;  // tangent offsets
    Eigen::MatrixXd J;
    Eigen::VectorXd r0;
  };
  explicit MarginalPrior(std::shared_ptr<const Data> data);
  std::shared_ptr<const Data> data_;
};

struct Marginalization {
  std::unique_ptr<MarginalPrior> prior;
  std::vector<double*> blocks;  // the prior's parameter blocks (the kept ones), in its order
  int rank = 0;                 // rows of J: the directions the prior constrains
  int dropped = 0;              // directions of H_mm dropped under the floor
};

// Fails (kInvalidArgument) on malformed input, (kOptimizerFailed) when a cost cannot be
// evaluated or the kept blocks receive no information.
Result<Marginalization> marginalize(const std::vector<LinearTerm>& terms, const std::vector<LinearBlock>& blocks,
                                    double relative_floor = kDefaultRelativeFloor);

}  // namespace apace

#pragma once
// APACE's covisibility reward for yaw optimization: -sum_i mu(s_i, s_{i+1}) over consecutive
// yaw knots, where by the decomposable model mu = sum_j c_ij v3(i) v3(i+1) and
// c_ij = s_ij v1(i) v1(i+1) v2(i) v2(i+1) is held constant (the paper's decomposition, with
// s_ij the feature's sample weight in the knot pair's bounded subset), evaluated at the
// searched yaw primitives. Only v3 is differentiated with respect to yaw.
// fix_constants() keeps, per pair, only the features whose c_ij can matter (>= kMinWeight),
// packed column-wise; evaluate() then costs two small matrix-vector products per knot pair.
#include <span>
#include <vector>

#include "apace/planner/knot_perception.hpp"
#include "apace/yaw/yaw_optimizer.hpp"

namespace apace {

class YawCovisibilityTerm final : public YawCostTerm {
 public:
  // A feature whose constant factor is below this adds at most this much to mu at any yaw.
  static constexpr double kMinWeight = 1e-6;

  Status configure(const KnotPerception* knots);
  // Fixes c_ij at the given knot yaws (one per knot).
  void fix_constants(std::span<const double> knot_yaw_rad) noexcept;
  std::string_view name() const noexcept override { return "covisibility"; }
  double evaluate(std::span<const double> xi, double dt, std::span<double> grad) const noexcept override;
  // Covisibility of the knot yaws (without the minus sign), for summaries.
  double covisibility(std::span<const double> knot_yaw_rad) const noexcept;
  // Features kept by fix_constants over all pairs.
  int active_features() const noexcept;

 private:
  const KnotPerception* knots_ = nullptr;
  int pairs_ = 0;                    // pairs fixed by fix_constants
  int max_per_pair_ = 0;
  Eigen::Matrix3Xd bearings_[2];     // kept features' bearings per pair slot, per side
  Eigen::VectorXd c_;                // their constant factors
  std::vector<int> count_;           // kept features per pair
  // Evaluation scratch (evaluate() is const for the optimizer's interface).
  mutable Eigen::VectorXd v3_[2], dv3_[2];
  mutable Eigen::MatrixX2d dots_;
};

}  // namespace apace

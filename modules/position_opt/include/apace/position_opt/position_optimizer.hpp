#pragma once
// Stage 1: optimizes the free control points of a position spline under a weighted sum of
// cost terms. The first three control points encode the start state (position, velocity,
// acceleration) and the last three the goal at rest; both are held fixed, so the start and
// end constraints hold exactly. With set_variable_knot_span(true) the knot span dt is a
// variable too, as in the paper (within [dt0 / 2, 2 dt0] of the span it starts from; the
// start control points follow dt so that they keep encoding the same start state). When the result
// still breaks the velocity or acceleration limits, the planner re-allocates time (see
// planner/README.md).
#include <Eigen/Core>
#include <array>
#include <string_view>
#include <vector>

#include "apace/core/error.hpp"
#include "apace/optim/minimizer.hpp"
#include "apace/position_opt/cost_terms.hpp"

namespace apace {

inline constexpr int kMaxPositionCostTerms = 8;

struct WeightedTerm {
  PositionCostTerm* term = nullptr;
  double weight = 0.0;
};

// Cost value of each term at one point, for summaries.
struct CostBreakdown {
  std::array<std::string_view, kMaxPositionCostTerms> names{};
  std::array<double, kMaxPositionCostTerms> values{};  // unweighted
  std::array<double, kMaxPositionCostTerms> weights{};
  int count = 0;
  double total() const noexcept;
};

class PositionOptimizer {
 public:
  // Sizes every buffer for splines of up to max_control_points control points.
  Status configure(int max_control_points);
  int max_control_points() const noexcept { return max_ctrl_; }

  void clear_terms() noexcept { num_terms_ = 0; }
  Status add_term(PositionCostTerm* term, double weight);
  // Changes the weight of the term added as number `index` (0-based); false if out of range.
  bool set_weight(int index, double weight) noexcept;
  double weight(int index) const noexcept { return index >= 0 && index < num_terms_ ? terms_[index].weight : 0.0; }

  // Whether optimize() also varies the knot span (off by default).
  void set_variable_knot_span(bool on) noexcept { variable_dt_ = on; }
  bool variable_knot_span() const noexcept { return variable_dt_; }

  // Optimizes ctrl (3 x N, N >= 7) in place, starting at knot span dt. The knot span of the
  // result is optimized_dt() (dt itself when the span is fixed; after a failed bind, the
  // previous run's). prepare_terms = false keeps
  // what the terms fixed at the last run's start (a run continuing from where one ended).
  MinimizeResult optimize(Eigen::Matrix3Xd& ctrl, double dt, const MinimizerBudget& budget,
                          bool prepare_terms = true);
  double optimized_dt() const noexcept { return dt_; }

  // Weighted total and gradient w.r.t. all control points (grad: 3 x N, overwritten).
  double total_cost(const Eigen::Matrix3Xd& ctrl, double dt, Eigen::Matrix3Xd* grad);
  CostBreakdown breakdown(const Eigen::Matrix3Xd& ctrl, double dt) const;

  // Objective over the free control points; public so tests can check its gradient.
  class FreeObjective final : public Objective {
   public:
    explicit FreeObjective(PositionOptimizer* owner) : owner_(owner) {}
    double evaluate(std::span<const double> x, std::span<double> grad) override;

   private:
    PositionOptimizer* owner_;
  };
  // Prepares the objective for ctrl at dt (copies ctrl into the work buffer). The free
  // variables are the control points 3 .. N-4 (column-major) and, with a variable knot span,
  // u last, where the span is dt exp(ln 2 tanh(u / ln 2)).
  Status bind(const Eigen::Matrix3Xd& ctrl, double dt);
  FreeObjective& objective() noexcept { return objective_; }
  int num_free_variables() const noexcept { return 3 * (n_ - 6) + (variable_dt_ ? 1 : 0); }

 private:
  double evaluate_full(double* grad_full, double* grad_dt) noexcept;  // on work_ at dt_
  // Sets dt_ from the span variable u and the start control points for it; false when not finite.
  bool set_knot_span(double u) noexcept;
  // d/d(dt) of the cost through the start control points, given dcost/dQ in grad_full.
  double start_points_dt_gradient(const double* grad_full) const noexcept;

  int max_ctrl_ = 0;
  std::array<WeightedTerm, kMaxPositionCostTerms> terms_{};
  int num_terms_ = 0;
  int n_ = 0;        // control points in the bound problem
  double dt_ = 0.1;  // current knot span
  double dt0_ = 0.1;  // knot span given to bind()
  bool variable_dt_ = false;
  Eigen::Vector3d start_p_ = Eigen::Vector3d::Zero(), start_v_ = Eigen::Vector3d::Zero(),
                  start_a_ = Eigen::Vector3d::Zero();  // encoded by the first three control points
  std::vector<double> work_;       // 3 x max_ctrl_: current full control points
  std::vector<double> grad_full_;  // 3 x max_ctrl_
  std::vector<double> term_grad_;  // 3 x max_ctrl_
  std::vector<double> x_;          // free variables
  Minimizer minimizer_;
  FreeObjective objective_{this};
};

}  // namespace apace

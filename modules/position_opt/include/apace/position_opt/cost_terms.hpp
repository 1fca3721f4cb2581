#pragma once
// Stage-1 cost functors over position control points Q (3 x N, column-major) and the knot
// span dt. Each term returns its unweighted value and ADDS its gradient dCost/dQ into `grad`
// (all N columns; the optimizer discards the fixed ones) and, when `grad_dt` is given,
// dCost/d(dt) with Q held fixed into *grad_dt (the optimizer adds the start control points'
// own dependence on dt). Terms hold non-owning pointers to what they read and never allocate
// while evaluating.
#include <Eigen/Core>
#include <string_view>

#include "apace/map/esdf.hpp"

namespace apace {

using ControlPointsView = Eigen::Map<const Eigen::Matrix3Xd>;
using ControlGradView = Eigen::Map<Eigen::Matrix3Xd>;

class PositionCostTerm {
 public:
  virtual ~PositionCostTerm() = default;
  virtual std::string_view name() const noexcept = 0;
  // Called once before each optimization run with its starting point, so a term can fix
  // what must stay constant during the run (APACE's feature sets). Must not allocate.
  virtual void prepare(const ControlPointsView& /*q*/, double /*dt*/) noexcept {}
  double evaluate(const ControlPointsView& q, double dt, ControlGradView& grad,
                  double* grad_dt = nullptr) const noexcept {
    return do_evaluate(q, dt, grad, grad_dt);
  }

 private:
  virtual double do_evaluate(const ControlPointsView& q, double dt, ControlGradView& grad,
                             double* grad_dt) const noexcept = 0;
};

// Integral of the squared jerk (exact for cubic segments).
class SmoothnessCost final : public PositionCostTerm {
 public:
  std::string_view name() const noexcept override { return "smoothness"; }

 private:
  double do_evaluate(const ControlPointsView& q, double dt, ControlGradView& grad,
                     double* grad_dt) const noexcept override;
};

// sum over curve samples of (clearance - d)^2 where the ESDF distance d < clearance, times
// the sample's time step, so the value does not depend on how densely we sample. The time
// step is that of the span given to prepare() (the span given to evaluate() before any
// prepare()): with the span free, flying past an obstacle faster must not lower its penalty.
class CollisionCost final : public PositionCostTerm {
 public:
  CollisionCost(const Esdf* esdf, double clearance_m, int samples_per_segment)
      : esdf_(esdf), clearance_m_(clearance_m), samples_(samples_per_segment) {}
  std::string_view name() const noexcept override { return "collision"; }
  void prepare(const ControlPointsView& /*q*/, double dt) noexcept override { prepared_dt_ = dt; }

 private:
  double do_evaluate(const ControlPointsView& q, double dt, ControlGradView& grad,
                     double* grad_dt) const noexcept override;
  const Esdf* esdf_;
  double clearance_m_;
  int samples_;
  double prepared_dt_ = 0.0;  // 0: none yet
};

// Velocity and acceleration control points (whose convex hulls bound the curve's
// derivatives) beyond their limits: sum of (|V| - vlim)^2 and (|A| - alim)^2 where positive.
class FeasibilityCost final : public PositionCostTerm {
 public:
  FeasibilityCost(double v_limit_mps, double a_limit_mps2) : v_lim_(v_limit_mps), a_lim_(a_limit_mps2) {}
  std::string_view name() const noexcept override { return "feasibility"; }

 private:
  double do_evaluate(const ControlPointsView& q, double dt, ControlGradView& grad,
                     double* grad_dt) const noexcept override;
  double v_lim_;
  double a_lim_;
};

// The paper's agility term: the flight time (N - 3) dt of the spline. It depends on dt
// alone, so it acts only when the knot span is a variable (PositionOptimizer).
class TimeCost final : public PositionCostTerm {
 public:
  std::string_view name() const noexcept override { return "time"; }

 private:
  double do_evaluate(const ControlPointsView& q, double dt, ControlGradView& grad,
                     double* grad_dt) const noexcept override;
};

}  // namespace apace

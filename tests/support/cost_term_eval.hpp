#pragma once
// Evaluates a stage-1 cost term on a control-point matrix with a fresh zero gradient, and
// its knot-span derivative against central differences.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "apace/position_opt/cost_terms.hpp"

namespace apace::testing {

inline double eval_term(const PositionCostTerm& term, const Eigen::Matrix3Xd& q, double dt, Eigen::Matrix3Xd* grad,
                        double* grad_dt = nullptr) {
  Eigen::Matrix3Xd g = Eigen::Matrix3Xd::Zero(3, q.cols());
  const ControlPointsView qv(q.data(), 3, q.cols());
  ControlGradView gv(g.data(), 3, g.cols());
  const double f = term.evaluate(qv, dt, gv, grad_dt);
  if (grad) *grad = g;
  return f;
}

struct KnotSpanDerivative {
  double analytic = 0.0;
  double numeric = 0.0;
  double error() const { return std::abs(analytic - numeric) / std::max(1e-6, std::abs(numeric)); }
};

// d value / d dt at fixed control points: the term's own and a central difference.
inline KnotSpanDerivative knot_span_derivative(const PositionCostTerm& term, const Eigen::Matrix3Xd& q, double dt,
                                               double rel_step = 1e-6) {
  KnotSpanDerivative d;
  eval_term(term, q, dt, nullptr, &d.analytic);
  const double h = rel_step * dt;
  d.numeric = (eval_term(term, q, dt + h, nullptr) - eval_term(term, q, dt - h, nullptr)) / (2.0 * h);
  return d;
}

}  // namespace apace::testing

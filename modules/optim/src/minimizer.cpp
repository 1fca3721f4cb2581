#include "apace/optim/minimizer.hpp"

#include <nlopt.h>

#include <algorithm>
#include <cmath>
#include <limits>


namespace apace {

namespace {
constexpr int kMaxRestarts = 8;
}

std::string_view stop_reason_name(StopReason r) noexcept {
  switch (r) {
    case StopReason::kConverged: return "converged";
    case StopReason::kMaxIterations: return "max_iterations";
    case StopReason::kTimeBudget: return "time_budget";
    case StopReason::kNumerical: return "numerical";
    case StopReason::kStalled: return "stalled";
    case StopReason::kFailed: return "failed";
    case StopReason::kSkipped: return "skipped";
  }
  return "unknown";
}

Status Minimizer::configure(int max_variables) {
  if (max_variables <= 0) return make_error(ErrorCode::kInvalidArgument, "minimizer needs >= 1 variable");
  best_x_.assign(static_cast<size_t>(max_variables), 0.0);
  return {};
}

struct MinimizerCallback {
  static double call(unsigned n, const double* x, double* grad, void* data) {
    auto* self = static_cast<Minimizer*>(data);
    std::span<const double> xs(x, n);
    std::span<double> gs = grad ? std::span<double>(grad, n) : std::span<double>();
    const double f = self->objective_->evaluate(xs, gs);
    ++self->evaluations_;
    bool finite = std::isfinite(f);
    for (double g : gs) finite = finite && std::isfinite(g);
    if (!finite) {
      // Stop rather than let the line search wander on garbage; the best point is kept.
      self->numerical_trouble_ = true;
      nlopt_force_stop(static_cast<nlopt_opt>(self->opt_));
      for (double& g : gs) g = 0.0;
      return std::numeric_limits<double>::max();
    }
    if (f < self->best_f_) {
      self->best_f_ = f;
      std::copy(x, x + n, self->best_x_.begin());
    }
    // NLopt's maxeval counts every call; stopping ourselves also covers its line searches.
    // The time budget is checked here too, on the injected clock (NLopt's maxtime reads the
    // wall clock itself), after every evaluation as NLopt would.
    if (self->evaluations_ >= self->max_evaluations_) nlopt_force_stop(static_cast<nlopt_opt>(self->opt_));
    if (self->out_of_time()) {
      self->time_expired_ = true;
      nlopt_force_stop(static_cast<nlopt_opt>(self->opt_));
    }
    return f;
  }
};

void Minimizer::set_clock(const MonotonicClock* clock) noexcept { clock_ = clock != nullptr ? clock : &steady_clock(); }

bool Minimizer::out_of_time() const noexcept {
  return max_time_s_ > 0.0 && clock_->now_s() - start_s_ >= max_time_s_;
}

MinimizeResult Minimizer::minimize(Objective& objective, std::span<double> x, const MinimizerBudget& budget) {
  MinimizeResult result;
  start_s_ = clock_->now_s();
  max_time_s_ = budget.max_time_s;
  const auto n = static_cast<unsigned>(x.size());
  if (n == 0 || budget.max_evaluations <= 0) return result;  // kSkipped
  if (n > best_x_.size()) {
    result.reason = StopReason::kFailed;
    return result;
  }
  objective_ = &objective;
  evaluations_ = 0;
  max_evaluations_ = budget.max_evaluations;
  numerical_trouble_ = false;
  time_expired_ = false;
  best_f_ = std::numeric_limits<double>::infinity();
  std::copy(x.begin(), x.end(), best_x_.begin());

  // Value at the start, so the result can report how much the run gained.
  result.initial_cost = objective.evaluate(x, {});
  if (std::isfinite(result.initial_cost)) best_f_ = result.initial_cost;

  // L-BFGS's line search gives up (NLOPT_FAILURE / ROUNDOFF_LIMITED) on the kinks of penalty
  // terms; restarting from the best point with fresh curvature memory usually goes on
  // improving, so do that while the budgets last and each restart still gains.
  nlopt_result code = NLOPT_FAILURE;
  double restart_f = best_f_;
  for (int restart = 0; restart <= kMaxRestarts; ++restart) {
    const int evals_left = max_evaluations_ - evaluations_;
    if (evals_left <= 0 || time_expired_ || out_of_time()) {
      time_expired_ = time_expired_ || (evals_left > 0);
      break;
    }
    nlopt_opt opt = nlopt_create(NLOPT_LD_LBFGS, n);
    if (opt == nullptr) {
      code = NLOPT_OUT_OF_MEMORY;
      break;
    }
    opt_ = opt;
    nlopt_set_min_objective(opt, &MinimizerCallback::call, this);
    nlopt_set_maxeval(opt, evals_left + 1);
    if (budget.xtol_rel > 0.0) nlopt_set_xtol_rel(opt, budget.xtol_rel);
    if (budget.ftol_rel > 0.0) nlopt_set_ftol_rel(opt, budget.ftol_rel);
    if (budget.lbfgs_memory > 0) nlopt_set_vector_storage(opt, static_cast<unsigned>(budget.lbfgs_memory));
    std::copy(best_x_.begin(), best_x_.begin() + n, x.begin());
    double f_final = 0.0;
    code = nlopt_optimize(opt, x.data(), &f_final);
    nlopt_destroy(opt);
    opt_ = nullptr;
    if (restart == 0) result.first_run_cost = best_f_;
    const bool stalled = code == NLOPT_FAILURE || code == NLOPT_ROUNDOFF_LIMITED;
    if (!stalled || numerical_trouble_) break;
    const bool gained = best_f_ < restart_f - 1e-12 * std::max(1.0, std::abs(restart_f));
    if (!gained) break;
    ++result.restarts;
    restart_f = best_f_;
  }

  std::copy(best_x_.begin(), best_x_.begin() + n, x.begin());
  result.nlopt_code = static_cast<int>(code);
  result.evaluations = evaluations_;
  result.best_cost = best_f_;
  result.time_s = clock_->now_s() - start_s_;
  if (numerical_trouble_) {
    result.reason = StopReason::kNumerical;
  } else if (time_expired_) {
    result.reason = StopReason::kTimeBudget;
  } else if (code == NLOPT_FAILURE || code == NLOPT_ROUNDOFF_LIMITED) {
    result.reason = StopReason::kStalled;
  } else if (code == NLOPT_MAXEVAL_REACHED || (code == NLOPT_FORCED_STOP && evaluations_ >= max_evaluations_)) {
    result.reason = StopReason::kMaxIterations;
  } else if (code > 0) {
    result.reason = StopReason::kConverged;
  } else {
    result.reason = StopReason::kFailed;
  }
  objective_ = nullptr;
  return result;
}

}  // namespace apace

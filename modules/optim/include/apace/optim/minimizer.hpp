#pragma once
// Bounded gradient-based minimization with NLopt's L-BFGS. Every call has an evaluation
// budget and a time budget (on steady_clock() unless set_clock() injects another, checked
// after every evaluation); the best iterate seen is returned whatever ends the run
// (convergence, a budget, a NaN from the objective, or an NLopt failure), so callers always
// get their best valid-so-far point back. configure() sizes the scratch buffers; minimize()
// itself allocates only inside NLopt (its object and L-BFGS work arrays, per call).
#include <span>
#include <string_view>
#include <vector>

#include "apace/core/error.hpp"
#include "apace/core/monotonic_clock.hpp"

namespace apace {

enum class StopReason {
  kConverged,      // xtol/ftol reached, or NLopt's success codes
  kMaxIterations,  // evaluation budget used up
  kTimeBudget,     // wall-time budget used up
  kNumerical,      // objective returned NaN/inf
  kStalled,        // the line search could not improve any more (after restarts)
  kFailed,         // NLopt refused (bad dimension, out of memory)
  kSkipped,        // not run (no variables, or no time left)
};
std::string_view stop_reason_name(StopReason r) noexcept;

struct MinimizerBudget {
  int max_evaluations = 300;  // > 0
  double max_time_s = 0.0;    // <= 0 means no time limit (deterministic runs)
  double xtol_rel = 1e-5;
  double ftol_rel = 1e-7;
  int lbfgs_memory = 8;       // L-BFGS correction pairs; NLopt's own default (0) is far larger and slower
};

struct MinimizeResult {
  StopReason reason = StopReason::kSkipped;
  int evaluations = 0;
  double initial_cost = 0.0;
  double best_cost = 0.0;
  double time_s = 0.0;
  int nlopt_code = 0;
  int restarts = 0;  // L-BFGS restarts from the best point after a stalled line search
  double first_run_cost = 0.0;  // best cost when the first L-BFGS run ended (before restarts)
};

// The function being minimized. `grad` is empty when NLopt only wants the value.
class Objective {
 public:
  virtual ~Objective() = default;
  virtual double evaluate(std::span<const double> x, std::span<double> grad) = 0;
};

class Minimizer {
 public:
  Status configure(int max_variables);
  int max_variables() const noexcept { return static_cast<int>(best_x_.size()); }
  // x holds the initial point and receives the best point found. x.size() <= max_variables().
  MinimizeResult minimize(Objective& objective, std::span<double> x, const MinimizerBudget& budget);
  // The clock the time budget is measured on; nullptr restores steady_clock(). It must
  // outlive every later minimize().
  void set_clock(const MonotonicClock* clock) noexcept;

 private:
  friend struct MinimizerCallback;
  bool out_of_time() const noexcept;
  Objective* objective_ = nullptr;
  std::vector<double> best_x_;
  double best_f_ = 0.0;
  int evaluations_ = 0;
  int max_evaluations_ = 0;
  bool numerical_trouble_ = false;
  bool time_expired_ = false;
  const MonotonicClock* clock_ = &steady_clock();
  double start_s_ = 0.0;
  double max_time_s_ = 0.0;
  void* opt_ = nullptr;  // nlopt_opt during a call
};

}  // namespace apace

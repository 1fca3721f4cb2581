// The bounded L-BFGS driver: NLopt's own per-call work memory, measured (the one heap use
// the no-allocation rule for cost evaluations leaves outside: see modules/optim/README.md).
#include <gtest/gtest.h>
#include <malloc.h>

#include <cmath>
#include <iostream>
#include <limits>
#include <vector>

#include "apace/core/monotonic_clock.hpp"
#include "apace/optim/minimizer.hpp"

namespace apace {
namespace {

// A banded quadratic like the jerk term (second differences), with its minimum at x = 1;
// records the heap bytes in use at every evaluation.
class BandedQuadratic final : public Objective {
 public:
  double evaluate(std::span<const double> x, std::span<double> grad) override {
    peak_in_use = std::max(peak_in_use, mallinfo2().uordblks);
    double f = 0.0;
    if (!grad.empty()) std::fill(grad.begin(), grad.end(), 0.0);
    for (size_t i = 0; i < x.size(); ++i) {
      const double e = x[i] - 1.0;
      f += e * e;
      if (!grad.empty()) grad[i] += 2.0 * e;
      if (i + 2 < x.size()) {
        const double d = x[i] - 2.0 * x[i + 1] + x[i + 2];
        f += 10.0 * d * d;
        if (!grad.empty()) {
          grad[i] += 20.0 * d;
          grad[i + 1] -= 40.0 * d;
          grad[i + 2] += 20.0 * d;
        }
      }
    }
    return f;
  }
  std::size_t peak_in_use = 0;
};

// Heap bytes NLopt holds during one minimize() over n variables.
std::size_t nlopt_work_bytes(int n, int memory) {
  Minimizer minimizer;
  EXPECT_TRUE(minimizer.configure(n));
  std::vector<double> x(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) x[static_cast<size_t>(i)] = std::sin(0.3 * i) + 0.01 * i;
  const std::vector<double> x0 = x;
  BandedQuadratic objective;
  MinimizerBudget budget{50, 0.0, 0.0, 0.0, memory};
  const std::size_t before = mallinfo2().uordblks;
  const MinimizeResult r = minimizer.minimize(objective, x, budget);
  EXPECT_GT(r.evaluations, 5);
  EXPECT_LT(r.best_cost, 1e-3 * objective.evaluate(x0, {}));
  return objective.peak_in_use > before ? objective.peak_in_use - before : 0;
}

TEST(Minimizer, NloptWorkMemoryIsLinearInTheVariablesAndStated) {
  if (mallinfo2().uordblks == 0) GTEST_SKIP() << "this allocator (a sanitizer's) does not report mallinfo2";
  const int m = 8;
  const std::size_t b150 = nlopt_work_bytes(150, m);
  const std::size_t b600 = nlopt_work_bytes(600, m);
  std::cout << "NLopt L-BFGS (m = " << m << ") heap during minimize: " << b150 << " B for n = 150, " << b600
            << " B for n = 600\n";
  RecordProperty("nlopt_bytes_n150", static_cast<int>(b150));
  RecordProperty("nlopt_bytes_n600", static_cast<int>(b600));
  // Luksan's L-BFGS keeps about (2m + 4) n + 2m doubles, plus NLopt's bounds and steps.
  const auto bound = [&](int n) { return sizeof(double) * static_cast<std::size_t>((2 * m + 10) * n + 2 * m) + 8192; };
  EXPECT_GT(b150, sizeof(double) * 2 * m * 150);  // it does hold the m correction pairs
  EXPECT_LE(b150, bound(150));
  EXPECT_LE(b600, bound(600));
  EXPECT_GT(b600, 3 * b150);                      // O(n), not a fixed pool
}

// A clock that moves only when the test says so.
class ManualClock final : public MonotonicClock {
 public:
  double now_s() const noexcept override { return now; }
  double now = 100.0;
};

// BandedQuadratic that costs `tick_s` of the manual clock per evaluation.
class TickingQuadratic final : public Objective {
 public:
  TickingQuadratic(ManualClock* clock, double tick_s) : clock_(clock), tick_s_(tick_s) {}
  double evaluate(std::span<const double> x, std::span<double> grad) override {
    clock_->now += tick_s_;
    ++calls;
    return inner_.evaluate(x, grad);
  }
  int calls = 0;

 private:
  ManualClock* clock_;
  double tick_s_;
  BandedQuadratic inner_;
};

std::vector<double> start_point(int n) {
  std::vector<double> x(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) x[static_cast<size_t>(i)] = std::sin(0.3 * i) + 0.01 * i;
  return x;
}

TEST(Minimizer, TimeBudgetIsMeasuredOnTheInjectedClock) {
  Minimizer minimizer;
  ASSERT_TRUE(minimizer.configure(200));
  ManualClock clock;
  minimizer.set_clock(&clock);
  TickingQuadratic objective(&clock, 0.001);
  std::vector<double> x = start_point(200);
  const MinimizerBudget budget{100000, 0.02, 0.0, 0.0, 8};
  const MinimizeResult r = minimizer.minimize(objective, x, budget);
  EXPECT_EQ(r.reason, StopReason::kTimeBudget);
  // 1 ms per evaluation and 20 ms of budget: the start value plus 19 more, checked after each.
  EXPECT_EQ(r.evaluations, 19);
  EXPECT_NEAR(r.time_s, 0.020, 1e-9);
  EXPECT_LT(r.best_cost, r.initial_cost);
  std::vector<double> x_check = x;
  EXPECT_DOUBLE_EQ(objective.evaluate(x_check, {}), r.best_cost);  // x is the best iterate
}

TEST(Minimizer, AStoppedClockNeverEndsARunOnTime) {
  Minimizer minimizer;
  ASSERT_TRUE(minimizer.configure(50));
  ManualClock clock;
  minimizer.set_clock(&clock);
  TickingQuadratic objective(&clock, 0.0);  // no time passes on this clock, however long it runs
  std::vector<double> x = start_point(50);
  const MinimizerBudget budget{400, 1e-12, 1e-10, 1e-12, 8};
  const MinimizeResult r = minimizer.minimize(objective, x, budget);
  EXPECT_NE(r.reason, StopReason::kTimeBudget);
  EXPECT_GT(r.evaluations, 20);
  EXPECT_LT(r.best_cost, 1e-6 * r.initial_cost);
}

TEST(Minimizer, NoTimeLeftAtTheStartSkipsNlopt) {
  Minimizer minimizer;
  ASSERT_TRUE(minimizer.configure(20));
  ManualClock clock;
  minimizer.set_clock(&clock);
  TickingQuadratic objective(&clock, 1.0);  // the start value alone uses the budget up
  std::vector<double> x = start_point(20);
  const std::vector<double> x0 = x;
  const MinimizeResult r = minimizer.minimize(objective, x, MinimizerBudget{100, 0.5, 0.0, 0.0, 8});
  EXPECT_EQ(r.reason, StopReason::kTimeBudget);
  EXPECT_EQ(r.evaluations, 0);
  EXPECT_EQ(x, x0);
}

// Finite on x[0] < 0.5 only: the descent from x = 0 towards the minimum at 1 crosses into NaN.
class NanBeyondHalf final : public Objective {
 public:
  double evaluate(std::span<const double> x, std::span<double> grad) override {
    if (x[0] > 0.5) return std::numeric_limits<double>::quiet_NaN();
    double f = 0.0;
    for (size_t i = 0; i < x.size(); ++i) {
      f += (x[i] - 1.0) * (x[i] - 1.0);
      if (!grad.empty()) grad[i] = 2.0 * (x[i] - 1.0);
    }
    return f;
  }
};

TEST(Minimizer, NanFromTheObjectiveStopsTheRunAndKeepsTheBestFinitePoint) {
  Minimizer minimizer;
  ASSERT_TRUE(minimizer.configure(3));
  NanBeyondHalf objective;
  std::vector<double> x{0.0, 0.0, 0.0};
  const MinimizeResult r = minimizer.minimize(objective, x, MinimizerBudget{200, 0.0, 0.0, 0.0, 8});
  EXPECT_EQ(r.reason, StopReason::kNumerical);
  ASSERT_TRUE(std::isfinite(r.best_cost));
  EXPECT_LE(r.best_cost, r.initial_cost);
  for (double v : x) EXPECT_TRUE(std::isfinite(v));
  EXPECT_LE(x[0], 0.5);
  EXPECT_DOUBLE_EQ(objective.evaluate(x, {}), r.best_cost);
}

// An anisotropic quadratic whose gradient points uphill on calls 5..10: the first L-BFGS
// run gains, then its line search gives up on the wrong slope. A restart from the best
// point with fresh curvature memory finds the minimum.
class SlopeGlitch final : public Objective {
 public:
  double evaluate(std::span<const double> x, std::span<double> grad) override {
    ++calls;
    const bool glitch = calls > 4 && calls <= 10;
    double f = 0.0;
    for (size_t i = 0; i < x.size(); ++i) {
      const double w = 1.0 + 10.0 * static_cast<double>(i);
      const double e = x[i] - 1.0;
      f += w * e * e;
      if (!grad.empty()) grad[i] = (glitch ? -2.0 : 2.0) * w * e;
    }
    return f;
  }
  int calls = 0;
};

TEST(Minimizer, RestartsFromTheBestPointAfterAStalledLineSearch) {
  Minimizer minimizer;
  ASSERT_TRUE(minimizer.configure(5));
  SlopeGlitch objective;
  std::vector<double> x{0.0, -1.0, 2.0, 3.0, -4.0};
  const MinimizeResult r = minimizer.minimize(objective, x, MinimizerBudget{3000, 0.0, 0.0, 0.0, 8});
  EXPECT_EQ(r.restarts, 1);
  EXPECT_LT(r.first_run_cost, r.initial_cost);  // the first run gained before it stalled...
  EXPECT_GT(r.first_run_cost, 1.0);
  EXPECT_LT(r.best_cost, 1e-12);                 // ...and the restart went on to the minimum
  EXPECT_EQ(r.reason, StopReason::kConverged);
  for (double v : x) EXPECT_NEAR(v, 1.0, 1e-6);
}

TEST(Minimizer, NoRestartWhenTheStalledRunGainedNothing) {
  Minimizer minimizer;
  ASSERT_TRUE(minimizer.configure(5));
  SlopeGlitch objective;
  objective.calls = 3;  // uphill from the first gradient on: nothing is ever gained
  std::vector<double> x{0.0, -1.0, 2.0, 3.0, -4.0};
  const std::vector<double> x0 = x;
  const MinimizeResult r = minimizer.minimize(objective, x, MinimizerBudget{3000, 0.0, 0.0, 0.0, 8});
  EXPECT_EQ(r.restarts, 0);
  EXPECT_EQ(r.reason, StopReason::kStalled);
  EXPECT_EQ(x, x0);
}

}  // namespace
}  // namespace apace

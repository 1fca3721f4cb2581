// The bounded L-BFGS driver: NLopt's own per-call work memory, measured (the one heap use
// the no-allocation rule for cost evaluations leaves outside: see modules/optim/README.md).
#include <gtest/gtest.h>
#include <malloc.h>

#include <cmath>
#include <iostream>
#include <vector>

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

}  // namespace
}  // namespace apace

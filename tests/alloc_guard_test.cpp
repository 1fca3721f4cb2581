// The allocation guard (tests/support/alloc_guard.hpp): a scope that allocates nothing passes;
// a limit allows that many; an allocation beyond it — a deliberate Eigen allocation, a plain
// new — aborts at the allocating call with the call's stack on stderr (or, where malloc is not
// interposed, with Eigen's own EIGEN_RUNTIME_NO_MALLOC assertion); nested guards restore the
// enclosing one. Death tests in gtest's default "fast" style (fork, no re-exec: the cross
// build runs under qemu-user, which cannot exec the target binary from inside).
#include <gtest/gtest.h>

#include <Eigen/Core>

#include "support/alloc_counter.hpp"
#include "support/alloc_guard.hpp"

namespace apace::testing {
// Not in an anonymous namespace: the test binary exports its symbols (ENABLE_EXPORTS), so the
// printed stack names the allocating frames and the death tests can look for them.

// Kept from the optimizer: volatile sinks (a new-expression whose result is unused may be
// elided, and with it the allocation).
volatile double g_sink = 0.0;
void* volatile g_escape = nullptr;

[[gnu::noinline]] void allocate_one() {
  int* p = new int(7);
  g_escape = p;
  delete static_cast<int*>(g_escape);
}

TEST(AllocationGuard, AScopeThatAllocatesNothingPasses) {
  AllocationGuard guard({.eigen = true});
  Eigen::Matrix<double, 6, 6> a = Eigen::Matrix<double, 6, 6>::Identity();
  for (int i = 0; i < 10; ++i) a = a * 1.5 + Eigen::Matrix<double, 6, 6>::Ones();
  g_sink = a.sum();
  EXPECT_EQ(guard.count(), 0u);
}

TEST(AllocationGuard, ALimitAllowsThatMany) {
  std::size_t n = 0;
  {
    AllocationGuard guard({.max_allocations = 2});
    allocate_one();
    allocate_one();
    n = guard.count();
  }
  EXPECT_EQ(n, 2u);
}

TEST(AllocationGuard, NestedGuardsRestoreTheEnclosingOne) {
  std::size_t inner_count = 0, outer_count = 0;
  {
    AllocationGuard outer({.max_allocations = 10});
    {
      AllocationGuard inner({.max_allocations = 3});
      for (int i = 0; i < 3; ++i) allocate_one();
      inner_count = inner.count();
    }
    outer_count = outer.count();
  }
  EXPECT_EQ(inner_count, 3u);
  EXPECT_EQ(outer_count, 3u) << "the inner scope's allocations are the outer's too";
  EXPECT_DEATH(
      {
        AllocationGuard outer({.max_allocations = 3});
        {
          AllocationGuard inner({.max_allocations = 5});
          for (int i = 0; i < 3; ++i) allocate_one();
        }
        allocate_one();  // the outer limit again
      },
      "AllocationGuard: allocation in a guarded scope \\(4 allocations, limit 3\\)");
  // An inner guard is never looser than what the outer one still allows.
  EXPECT_DEATH(
      {
        AllocationGuard outer({.max_allocations = 3});
        allocate_one();
        AllocationGuard inner({.max_allocations = 5});
        for (int i = 0; i < 3; ++i) allocate_one();
      },
      "AllocationGuard: allocation in a guarded scope \\(3 allocations, limit 2\\)");
}

TEST(AllocationGuardDeathTest, ADeliberateEigenAllocationFailsAtTheCall) {
  // Eigen's assertion comes first where asserts are on; else the interposed malloc.
  const char* expected = thread_allocation_sees_malloc()
                             ? "(heap allocation is forbidden|AllocationGuard: allocation in a guarded scope.*at:.*"
                               "ADeliberateEigenAllocationFailsAtTheCall_Test8TestBody)"
                             : "heap allocation is forbidden";
  EXPECT_DEATH(
      {
        AllocationGuard guard({.eigen = true});
        const Eigen::MatrixXd m = Eigen::MatrixXd::Ones(30, 30);
        g_sink = m.sum();
      },
      expected);
}

TEST(AllocationGuardDeathTest, APlainNewFailsAtTheCallWithItsStack) {
  EXPECT_DEATH(
      {
        AllocationGuard guard;
        allocate_one();
      },
      "AllocationGuard: allocation in a guarded scope \\(1 allocations, limit 0\\) at:.*_Znwm.*allocate_one.*APlainNewFailsAtTheCallWithItsStack_Test8TestBody");
}

}  // namespace apace::testing

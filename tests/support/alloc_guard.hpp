#pragma once
// The allocation guard (Drake's LimitMalloc): while armed on this thread, an allocation beyond
// its limit fails at the allocating call. The call's stack is printed on stderr
// (backtrace_symbols_fd: no allocation) and the process aborts, so a test reports the culprit
// rather than a count. It shares the interposition of alloc_counter.cpp (operator new and,
// outside sanitizer builds, malloc and its family), so library allocations fail it too.
//
// Test builds define EIGEN_RUNTIME_NO_MALLOC (tests/CMakeLists.txt). With `eigen`, the guard
// also switches Eigen's own heap check off for its scope: Eigen then asserts at its
// allocation where asserts are on (the Debug sanitizer builds, where malloc is not counted).
// Eigen's switch is process-wide: arm it only where no other thread uses Eigen's heap.
#include <cstddef>

#ifdef EIGEN_RUNTIME_NO_MALLOC
#include <Eigen/Core>
#endif

namespace apace::testing {

std::size_t thread_allocation_count() noexcept;  // alloc_counter.hpp

namespace detail {
struct GuardFrame {
  bool armed = false;
  std::size_t start = 0;
  std::size_t limit = 0;
};
// Arms this thread's guard (limit allocations from now on); returns the frame it replaced.
GuardFrame arm_guard(std::size_t limit) noexcept;
void restore_guard(const GuardFrame& previous) noexcept;
// Disarms this thread's guard for an exempt scope; resume_guard re-arms it with the allowance it
// had (the exempt scope's allocations not counted against it).
GuardFrame suspend_guard() noexcept;
void resume_guard(GuardFrame suspended) noexcept;
}  // namespace detail

struct AllocationGuardOptions {
  std::size_t max_allocations = 0;  // allowed in the scope
  bool eigen = false;               // also forbid Eigen's heap (see above)
};

// Arms the guard of this thread; an enclosing guard is restored at destruction, and bounds
// this one by what it still allows.
class AllocationGuard {
 public:
  explicit AllocationGuard(AllocationGuardOptions options = {}) noexcept
      : previous_(detail::arm_guard(options.max_allocations)), start_(thread_allocation_count()) {
#ifdef EIGEN_RUNTIME_NO_MALLOC
    if (options.eigen) {
      eigen_ = true;
      eigen_was_allowed_ = Eigen::internal::is_malloc_allowed();
      Eigen::internal::set_is_malloc_allowed(false);
    }
#endif
  }
  ~AllocationGuard() {
#ifdef EIGEN_RUNTIME_NO_MALLOC
    if (eigen_) Eigen::internal::set_is_malloc_allowed(eigen_was_allowed_);
#endif
    detail::restore_guard(previous_);
  }
  AllocationGuard(const AllocationGuard&) = delete;
  AllocationGuard& operator=(const AllocationGuard&) = delete;
  std::size_t count() const noexcept { return thread_allocation_count() - start_; }

 private:
  detail::GuardFrame previous_;
  std::size_t start_;
  bool eigen_ = false;
  bool eigen_was_allowed_ = true;
};

// A scope exempt from this thread's guard: a library call whose allocations are counted and
// listed elsewhere (OpenCV inside the VO: library_call_counter.hpp). An enclosing guard goes
// on with the allowance it had before the scope.
class AllocationExemption {
 public:
  AllocationExemption() noexcept : suspended_(detail::suspend_guard()) {}
  ~AllocationExemption() { detail::resume_guard(suspended_); }
  AllocationExemption(const AllocationExemption&) = delete;
  AllocationExemption& operator=(const AllocationExemption&) = delete;

 private:
  detail::GuardFrame suspended_;
};

}  // namespace apace::testing

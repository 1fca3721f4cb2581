#pragma once
// Counts heap allocations made by this thread inside a scope (Drake's LimitMalloc idea).
// Link tests/support/alloc_counter.cpp into a test binary: it replaces global operator new and,
// outside sanitizer builds, malloc and its family, so library allocations count too.
#include <cstddef>

namespace apace::testing {

std::size_t thread_allocation_count() noexcept;
// false in sanitizer builds: only operator new is counted there.
bool thread_allocation_sees_malloc() noexcept;

class AllocationCounter {
 public:
  AllocationCounter() : start_(thread_allocation_count()) {}
  std::size_t count() const noexcept { return thread_allocation_count() - start_; }

 private:
  std::size_t start_;
};

// Runs f() and adds the allocations it made to `into`: a library call's share told apart
// from the caller's (the DDS write path's own buffers, for instance).
template <class F>
void count_into(std::size_t& into, F&& f) {
  const std::size_t before = thread_allocation_count();
  f();
  into += thread_allocation_count() - before;
}

}  // namespace apace::testing

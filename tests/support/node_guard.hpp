#pragma once
// The allocation guard (alloc_guard.hpp) armed around every period of a node run in-process on
// run_node (rt/node_runner.hpp), after `warmup_steps` periods of start-up. An allocation in a
// guarded period aborts the test at the call, with its stack.
#include <atomic>
#include <cstdint>
#include <optional>

#include "apace/rt/node_runner.hpp"
#include "support/alloc_guard.hpp"

namespace apace::testing {

class GuardedSteps final : public rt::StepHook {
 public:
  // eigen: also forbid Eigen's heap, process-wide (only where no other thread of the test
  // process uses it).
  explicit GuardedSteps(std::uint64_t warmup_steps, bool eigen) noexcept : warmup_(warmup_steps), eigen_(eigen) {}
  void before_step(std::uint64_t index) noexcept override {
    if (index >= warmup_) guard_.emplace(AllocationGuardOptions{.max_allocations = 0, .eigen = eigen_});
  }
  void after_step(std::uint64_t) noexcept override {
    if (!guard_) return;
    guard_.reset();
    guarded_.fetch_add(1, std::memory_order_relaxed);
  }
  std::uint64_t guarded_steps() const noexcept { return guarded_.load(std::memory_order_relaxed); }

 private:
  std::uint64_t warmup_;
  bool eigen_;
  std::optional<AllocationGuard> guard_;
  std::atomic<std::uint64_t> guarded_{0};
};

}  // namespace apace::testing

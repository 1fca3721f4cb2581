#pragma once
// A LibraryCallProbe that counts this thread's heap allocations inside the marked OpenCV calls,
// per call (tests/support/alloc_counter sees them): what the VO's allocation tests list as
// OpenCV's, apart from the project's.
#include <array>
#include <cstddef>
#include <cstdio>

#include "apace/vio/library_call_probe.hpp"
#include "support/alloc_counter.hpp"

namespace apace::testing {

class CountingProbe final : public LibraryCallProbe {
 public:
  void enter(LibraryCall c) noexcept override {
    if (depth_++ == 0) current_ = c, start_ = thread_allocation_count();
  }
  void leave(LibraryCall) noexcept override {
    if (--depth_ != 0) return;
    const std::size_t n = thread_allocation_count() - start_;
    allocations_[static_cast<std::size_t>(current_)] += n;
    ++calls_[static_cast<std::size_t>(current_)];
    inside_ += n;
  }
  std::size_t inside() const noexcept { return inside_; }
  std::size_t allocations(std::size_t c) const noexcept { return allocations_[c]; }
  std::size_t calls(std::size_t c) const noexcept { return calls_[c]; }
  void clear() noexcept { allocations_ = {}, calls_ = {}, inside_ = 0; }

 private:
  int depth_ = 0;
  LibraryCall current_ = LibraryCall::kBuildPyramid;
  std::size_t start_ = 0, inside_ = 0;
  std::array<std::size_t, kLibraryCallCount> allocations_{}, calls_{};
};

// The per-call table over `frames` frames, and the project's count beside it.
inline void print_library_allocations(const CountingProbe& probe, std::size_t frames, std::size_t project) {
  std::printf("OpenCV's allocations on the front-end thread, %zu frames after warm-up (%s):\n", frames,
              thread_allocation_sees_malloc() ? "malloc seen" : "operator new only");
  std::size_t opencv = 0;
  const double n = static_cast<double>(frames > 0 ? frames : 1);
  for (std::size_t c = 0; c < kLibraryCallCount; ++c) {
    opencv += probe.allocations(c);
    std::printf("  %-30s %6zu calls %7zu allocations (%.1f per frame)\n", library_call_name(static_cast<LibraryCall>(c)),
                probe.calls(c), probe.allocations(c), static_cast<double>(probe.allocations(c)) / n);
  }
  std::printf("  total %zu (%.1f per frame); project code %zu\n", opencv, static_cast<double>(opencv) / n, project);
}

}  // namespace apace::testing

#pragma once
// The VO's OpenCV calls (library_call_probe.hpp) exempt from the allocation guard of the thread
// that makes them: the front end's rule is that project code allocates nothing after warm-up,
// while OpenCV's own allocations are counted per call (vio_source_alloc_test.cpp). Nested
// calls share the outermost exemption; the state is per thread.
#include <optional>

#include "apace/vio/library_call_probe.hpp"
#include "support/alloc_guard.hpp"

namespace apace::testing {

class GuardExemptLibraryCalls final : public LibraryCallProbe {
 public:
  void enter(LibraryCall) noexcept override {
    if (state().depth++ == 0) state().exemption.emplace();
  }
  void leave(LibraryCall) noexcept override {
    if (--state().depth == 0) state().exemption.reset();
  }

 private:
  struct State {
    int depth = 0;
    std::optional<AllocationExemption> exemption;
  };
  static State& state() noexcept {
    thread_local State s;
    return s;
  }
};

}  // namespace apace::testing

#pragma once
// The one runner of every real-time process (node.hpp): a main builds its node and calls
// run_node. In order: the log drain, stop signals, config with the command line's overrides,
// the transport (RouDi probed, UDP fallback), node.configure, the loop (ClockedLoop on
// clock.source, or CLOCK_MONOTONIC for a node that asks for it), node.bind, the schedule
// entry of the loop's thread, the worker threads; then step() every period until a signal,
// --duration, a lock-step end or the node's kStop, with loop status on rt/apace/loop_status
// every status_period_s; at the end the workers joined, node.finish(), the histograms file
// and one "stopped:" line.
#include <string_view>

#include "apace/rt/node.hpp"

namespace apace::rt {

// A seam around every period of the loop thread (loop status and step), for tests: the
// allocation guard of the closed-loop tests is armed in it (tests/support/node_guard.hpp).
class StepHook {
 public:
  virtual ~StepHook() = default;
  virtual void before_step(std::uint64_t index) noexcept = 0;  // index: steps run before this one
  virtual void after_step(std::uint64_t index) noexcept = 0;
};

// The process exit status: 0 clean stop, 1 runtime failure, 2 bad config.
int run_node(std::string_view name, const CommonOptions& options, Node& node, StepHook* hook = nullptr);

}  // namespace apace::rt

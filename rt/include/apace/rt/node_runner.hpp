#pragma once
// The one runner of every real-time process (node.hpp): a main builds its node and calls
// run_node. In order: the log drain, stop signals, config with the command line's overrides,
// the transport (RouDi probed, UDP fallback), the node and its configure, the loop
// (ClockedLoop on clock.source, or CLOCK_MONOTONIC for a node that asks for it), node.bind,
// the worker threads (before the loop thread takes its schedule entry: a thread inherits its
// creator's class), the loop thread's schedule entry; then step() every period until a signal,
// --duration, a lock-step end or the node's kStop, with loop status on rt/apace/loop_status
// every status_period_s; at the end the workers joined, node.finish(), the histograms file
// and one "stopped:" line.
#include <functional>
#include <memory>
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

// Builds the node once the transport is open and destroys it before the transport closes (its
// readers, writers and links go before their participant). The process exit status: 0 clean
// stop, 1 runtime failure, 2 bad config.
using NodeFactory = std::function<std::unique_ptr<Node>()>;
int run_node(std::string_view name, const CommonOptions& options, const NodeFactory& make_node,
             StepHook* hook = nullptr);

}  // namespace apace::rt

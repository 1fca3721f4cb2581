#pragma once
// A real-time process as a node, on the model of PX4's ModuleBase: the node runner
// (node_runner.hpp) owns signals, config and overrides, transport, the schedule, the loop
// (ClockedLoop: monotonic or lock-step), loop status, histograms and the shutdown summary; a
// node only says what the process does:
//   configure(ctx)  start-up: files, buffers, its Publication<T>s and Subscription<T>s, the
//                   loop's period, its worker threads. Everything the node allocates, it
//                   allocates here.
//   bind(loop)      the loop's lock-step gates, wake-ups and reported outputs
//   step(now)       one period at the loop's time: noexcept, no allocation, no blocking
//   finish()        after the loop: its error lines and exit status
//   summarize(json) the fields of its histograms file and "stopped:" line
#include <cstdint>
#include <ostream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "apace/core/worker.hpp"
#include "apace/rt/clocked_loop.hpp"
#include "apace/rt/process_common.hpp"
#include "apace/rt/pubsub.hpp"

namespace apace::rt {

// Why a node cannot start, with the exit status it maps to (2: bad config, 1: runtime).
struct StartFailure {
  int exit_code = 1;
  std::string message;
};
using StartStatus = Expected<void, StartFailure>;
inline Unexpected<StartFailure> bad_config(std::string message) {
  return Unexpected<StartFailure>{StartFailure{2, std::move(message)}};
}
inline Unexpected<StartFailure> cannot_start(std::string message) {
  return Unexpected<StartFailure>{StartFailure{1, std::move(message)}};
}
// A start-up result's error as a StartStatus with that exit status (success: success).
template <class R>
StartStatus start_status(const R& result, int exit_code) {
  if (result) return {};
  return Unexpected<StartFailure>{StartFailure{exit_code, result.error().message}};
}

enum class StepResult { kContinue, kStop };

class NodeContext {
 public:
  NodeContext(std::string_view name, const CommonOptions& options, const ProcessConfig& config,
              const Participant& participant) noexcept
      : name_(name), options_(options), config_(config), participant_(participant) {}

  std::string_view name() const noexcept { return name_; }
  const CommonOptions& options() const noexcept { return options_; }
  const ProcessConfig& config() const noexcept { return config_; }
  const Participant& participant() const noexcept { return participant_; }

  template <class T>
  Result<Subscription<T>> subscribe(const std::string& topic = MessageTraits<T>::kTopic) {
    return Subscription<T>::create(participant_, dds_errors_, topic);
  }
  template <class T>
  Result<Publication<T>> advertise(const std::string& topic = MessageTraits<T>::kTopic) {
    return Publication<T>::create(participant_, dds_errors_, topic);
  }

  // The loop: its period, the thread's name in the schedule, histograms and loop status
  // ("loop" unless set), and whether it follows clock.source or always runs on
  // CLOCK_MONOTONIC (a process that keeps its own time, such as the simulator).
  void set_period_ns(std::int64_t ns) noexcept { period_ns_ = ns; }
  void set_loop_name(std::string_view loop) noexcept { loop_name_ = loop; }
  void set_monotonic_only() noexcept { monotonic_only_ = true; }
  std::int64_t period_ns() const noexcept { return period_ns_; }
  std::string_view loop_name() const noexcept { return loop_name_; }
  bool monotonic_only() const noexcept { return monotonic_only_; }

  // Work beside the loop on a thread the runner owns (core/worker.hpp): started after bind,
  // named `thread` and scheduled by the schedule table's entry <process>/<thread>, stopped
  // and joined when the loop ends, before finish(). The worker must outlive the run. Under
  // lock-step a node hands over no workers: it runs that work inside its step, so a replay
  // stays bit-identical (apace-vio: the back end inline, one frame behind).
  void add_worker(std::string_view thread, Worker& worker) { workers_.emplace_back(std::string(thread), &worker); }
  const std::vector<std::pair<std::string, Worker*>>& workers() const noexcept { return workers_; }

  // Every DDS error of the node's publications and subscriptions.
  std::uint64_t dds_errors() const noexcept { return dds_errors_; }

 private:
  std::string_view name_;
  const CommonOptions& options_;
  const ProcessConfig& config_;
  const Participant& participant_;
  std::int64_t period_ns_ = 0;
  std::string_view loop_name_ = "loop";
  bool monotonic_only_ = false;
  std::uint64_t dds_errors_ = 0;
  std::vector<std::pair<std::string, Worker*>> workers_;
};

class Node {
 public:
  virtual ~Node() = default;
  virtual StartStatus configure(NodeContext& ctx) = 0;
  virtual Status bind(ClockedLoop& /*loop*/) { return {}; }
  virtual StepResult step(std::uint64_t now_ns) noexcept = 0;
  // Loop status: the input samples rejected so far, and the writes of the main output.
  virtual std::uint64_t dropped_messages() const noexcept { return 0; }
  virtual WriteCounters main_writes() const noexcept { return {}; }
  virtual int finish() { return 0; }
  virtual void summarize(std::ostream& /*json*/) const {}
};

}  // namespace apace::rt

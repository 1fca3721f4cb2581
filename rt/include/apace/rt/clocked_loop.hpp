#pragma once
// Drives a process's loop body from one of two clocks (config clock.source):
//   monotonic  a PeriodicLoop on CLOCK_MONOTONIC (flight);
//   lockstep   the simulated clock of a conductor (apace-replay --deterministic): the loop
//              waits for the next Clock_ addressed to this process on rt/apace/clock, then
//              until its latest sample on every gated input topic has header.seq >= the
//              Clock_'s required_seq for that topic, runs body(t) for every period boundary
//              t <= Clock_.now_ns (t is the process's "now": stamps, ages, timeouts), and
//              answers with a ClockAck_ carrying the last seq it wrote per output topic.
// In monotonic mode a loop may also wake on input (wake_on): the body then runs as soon as a
// sample arrives, and at the latest one period after the previous deadline.
// Every lockstep wait is bounded by clock.timeout_s (the conductor gone, an input lost):
// run() then ends with failure() naming what it waited for. Nothing in lockstep mode reads
// CLOCK_MONOTONIC except to measure work time and the timeout.
#include <dds/dds.h>

#include <atomic>
#include <cstdint>
#include <algorithm>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "apace/core/error.hpp"
#include "apace/rt/dds.hpp"
#include "apace/rt/messages.hpp"
#include "apace/rt/periodic_loop.hpp"
#include "apace/rt/process_common.hpp"
#include "apace/rt/process_config.hpp"

namespace apace::rt {

// The simulated time of a lock-step run's first step (not 0: 0 means "never" in stamps).
inline constexpr std::uint64_t kClockStartNs = 1'000'000'000ull;

class ClockedLoop {
 public:
  // `interrupt`: the stop-signal flag (install_stop_signals), seen while a lockstep wait blocks.
  static Result<ClockedLoop> create(const Participant& participant, std::string_view process, std::int64_t period_ns,
                                    const ClockSettings& clock, const std::atomic<bool>& interrupt);
  ClockedLoop(ClockedLoop&&) noexcept = default;
  ClockedLoop& operator=(ClockedLoop&&) noexcept = default;
  ~ClockedLoop();

  bool lockstep() const noexcept { return lockstep_; }

  // Lockstep only (no-ops otherwise), start-up: wait for `reader`'s samples to reach the
  // required seq of `topic` (a copying dds_read into buffers allocated here; the body still
  // takes the samples); report last_seq() as the last seq written on `topic` in every ack.
  template <class T>
  Status gate_input(msg::ClockTopic topic, const Reader<T>& reader) {
    if (!lockstep_) return {};
    auto storage = std::make_shared<std::vector<T>>(static_cast<std::size_t>(kLockstepDepth));
    return add_gate(topic, reader.get(), [storage](dds_entity_t r, std::uint64_t& seen) noexcept -> dds_return_t {
      void* buf[kLockstepDepth];
      dds_sample_info_t info[kLockstepDepth];
      for (int i = 0; i < kLockstepDepth; ++i) buf[i] = &(*storage)[static_cast<std::size_t>(i)];
      // Only samples not looked at yet: `seen` keeps the highest seq, and a camera pair is 600 KiB.
      const dds_return_t n = dds_read_mask(r, buf, info, kLockstepDepth, kLockstepDepth, DDS_NOT_READ_SAMPLE_STATE);
      for (dds_return_t i = 0; i < n; ++i)
        if (info[i].valid_data) seen = std::max<std::uint64_t>(seen, (*storage)[static_cast<std::size_t>(i)].header.seq);
      return n;
    });
  }
  void report_output(msg::ClockTopic topic, std::function<std::uint64_t()> last_seq);

  // Monotonic only (a no-op in lockstep, where gate_input orders the inputs), start-up: run()
  // also calls the body as soon as `reader` holds an unread sample, so a consumer picks it up
  // on arrival instead of up to a period later; the body must take what it reads (an unread
  // sample keeps waking the loop). Wake-up lateness is recorded for deadline wake-ups only;
  // data wake-ups are counted in stats().data_wakeups.
  template <class T>
  Status wake_on(const Reader<T>& reader) {
    return wake_on(reader.get());
  }
  // The same for a reader of any type (apace-record's, one per logged topic).
  Status wake_on(dds_entity_t reader) {
    if (lockstep_) return {};
    return add_wake(reader);
  }

  // The loop's current time: CLOCK_MONOTONIC, or in lockstep the simulated time of the body
  // being run (before the first step: kClockStartNs).
  std::uint64_t now_ns() const noexcept { return lockstep_ ? sim_now_ns_ : monotonic_ns(); }
  // --duration S as the body's stop time (0: none). Lockstep: 0, and run() ends after S
  // seconds of wall time instead.
  std::uint64_t stop_time_ns(double duration_s) noexcept;

  // Calls body(now_ns) until `stop` is set (or max_iterations ran, periodic only); see above.
  template <class Body>
  SysResult<int> run(Body&& body, const std::atomic<bool>& stop, std::uint64_t max_iterations = 0) noexcept {
    if (!lockstep_) return wake_waitset_.valid() ? run_woken(body, stop, max_iterations)
                                                 : periodic_.run(body, stop, max_iterations);
    while (!stop.load(std::memory_order_relaxed)) {
      if (!wait_step()) break;
      std::uint64_t ran = 0;
      while (next_due_ns_ <= step_now_ns_ && !stop.load(std::memory_order_relaxed)) {
        sim_now_ns_ = next_due_ns_;
        const std::uint64_t t0 = monotonic_ns();
        body(next_due_ns_);
        record_work(monotonic_ns() - t0);
        next_due_ns_ += static_cast<std::uint64_t>(period_ns_);
        ++ran;
      }
      sim_now_ns_ = step_now_ns_;
      ack(ran);
    }
    return 0;
  }

  std::int64_t period_ns() const noexcept { return period_ns_; }
  const LoopStats& stats() const noexcept { return lockstep_ || wake_waitset_.valid() ? stats_ : periodic_.stats(); }
  // Lockstep: why run() ended early (timeout, DDS error); empty after a signal, --duration
  // or the conductor's end command.
  const std::string& failure() const noexcept { return failure_; }
  std::uint64_t steps() const noexcept { return steps_; }

 private:
  ClockedLoop(std::int64_t period_ns) : period_ns_(period_ns), periodic_(period_ns) {}
  using Peek = std::function<dds_return_t(dds_entity_t reader, std::uint64_t& seen)>;
  Status add_gate(msg::ClockTopic topic, dds_entity_t reader, Peek peek);
  Status add_wake(dds_entity_t reader);
  // Blocks until an input of wake_on has an unread sample or until deadline_ns (monotonic).
  void wait_input(std::uint64_t deadline_ns) noexcept;
  template <class Body>
  SysResult<int> run_woken(Body& body, const std::atomic<bool>& stop, std::uint64_t max_iterations) noexcept {
    const auto period = static_cast<std::uint64_t>(period_ns_);
    std::uint64_t next = monotonic_ns() + period;
    while (!stop.load(std::memory_order_relaxed)) {
      wait_input(next);
      const std::uint64_t woke = monotonic_ns();
      if (woke >= next) {
        stats_.lateness.record(static_cast<std::int64_t>(woke - next));
        next += period;
      } else {
        ++stats_.data_wakeups;
      }
      body(woke);
      account_iteration(stats_, period_ns_, woke, monotonic_ns(), next);
      if (max_iterations != 0 && stats_.iterations >= max_iterations) break;
    }
    return 0;
  }

  bool wait_step() noexcept;  // false: end (command, signal, duration, failure)
  bool take_clock() noexcept;
  void ack(std::uint64_t iterations) noexcept;
  void record_work(std::uint64_t ns) noexcept;

  struct Gate {
    msg::ClockTopic topic;
    dds_entity_t reader = 0;
    std::uint64_t seen = 0;  // highest seq seen so far
    Peek peek;
  };
  std::int64_t period_ns_;
  PeriodicLoop periodic_;
  bool lockstep_ = false;
  const std::atomic<bool>* interrupt_ = nullptr;
  std::string process_;
  std::int64_t timeout_ns_ = 0;
  std::uint64_t wall_end_ns_ = 0;
  std::optional<Topic<msg::Clock>> clock_topic_;
  std::optional<Topic<msg::ClockAck>> ack_topic_;
  std::optional<Reader<msg::Clock>> clock_reader_;
  std::optional<Writer<msg::ClockAck>> ack_writer_;
  Entity waitset_;       // the clock reader
  Entity gate_waitset_;  // the gated input readers
  Entity wake_waitset_;  // monotonic: the wake_on readers (invalid: a plain PeriodicLoop)
  std::vector<Gate> gates_;
  std::vector<std::pair<msg::ClockTopic, std::function<std::uint64_t()>>> outputs_;
  msg::Clock clock_{};
  msg::ClockAck ack_{};
  std::uint64_t last_step_ = 0, step_now_ns_ = 0, next_due_ns_ = 0, sim_now_ns_ = kClockStartNs, steps_ = 0;
  bool started_ = false;
  LoopStats stats_;
  std::string failure_;
};

inline void fill_loop_status(msg::LoopStatus& out, std::string_view process, std::string_view loop, std::uint64_t seq,
                             std::uint64_t now_ns, const ClockedLoop& l, std::uint64_t dropped,
                             const WriteCounters& writes) noexcept {
  fill_loop_status(out, process, loop, seq, now_ns, l.period_ns(), l.stats(), dropped, writes);
}

}  // namespace apace::rt

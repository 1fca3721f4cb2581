#pragma once
// The VO's back end on its own thread, for flight: the front end posts a keyframe's job and
// never waits. One job at a time: a keyframe posted while a solve runs is dropped (counted),
// so the window may miss a keyframe but the front end never queues behind the optimizer. The
// result is picked up by the front end at a later frame (take(), non-blocking); a result of
// an older map epoch (a loss since the job was posted) is discarded. clear() empties the
// window before the next job. The solving thread serves it as a Worker (core/worker.hpp):
// its own WorkerThread, started in the constructor and joined in the destructor (RAII), or
// the host's (a node runner), which stops and joins it before the back end goes. The window
// is touched by that thread only.
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <thread>

#include "apace/core/worker.hpp"
#include "apace/vio/back_end_job.hpp"

namespace apace {

class AsyncBackEnd final : public Worker {
 public:
  // own_thread false: a host runs serve() on a thread of its own (see above).
  AsyncBackEnd(SlidingWindowBa window, bool own_thread);
  ~AsyncBackEnd();
  AsyncBackEnd(const AsyncBackEnd&) = delete;
  AsyncBackEnd& operator=(const AsyncBackEnd&) = delete;

  // Hands the job to the thread; false (job dropped) while a solve runs or its result waits.
  // Posted, *job is swapped with an earlier job's buffers (contents unspecified), for the
  // caller to fill again without allocating.
  bool post(BackEndJob& job);
  // The newest finished result, if any (never blocks on a running solve).
  std::optional<BackEndResult> take();
  void clear();
  // Blocks until the thread is idle (tests and shutdown only).
  void wait_idle();
  std::uint64_t dropped() const noexcept { return dropped_; }

  void serve() noexcept override;  // solves posted jobs until stop()
  void stop() noexcept override;

 private:
  SlidingWindowBa window_;
  std::mutex mutex_;
  std::condition_variable wake_, idle_;
  BackEndJob job_;          // the posted job (has_job_)
  BackEndJob running_;      // the one being solved; its buffers go back through job_
  bool has_job_ = false;
  std::optional<BackEndResult> result_;
  bool busy_ = false, clear_ = false, stop_ = false;
  std::uint64_t dropped_ = 0;
  std::optional<WorkerThread> own_thread_;  // last: starts after the members it uses
};

}  // namespace apace

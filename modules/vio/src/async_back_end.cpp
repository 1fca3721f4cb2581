// The VO's back end on its own thread (see async_back_end.hpp).
#include "apace/vio/async_back_end.hpp"

#include <utility>

namespace apace {

AsyncBackEnd::AsyncBackEnd(SlidingWindowBa window) : window_(std::move(window)), thread_([this] { run(); }) {}

AsyncBackEnd::~AsyncBackEnd() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_one();
  thread_.join();
}

bool AsyncBackEnd::post(BackEndJob job) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (busy_ || job_ || result_) {  // a job posted before the result is applied would carry the uncorrected map
      ++dropped_;
      return false;
    }
    job_ = std::move(job);
  }
  wake_.notify_one();
  return true;
}

std::optional<BackEndResult> AsyncBackEnd::take() {
  std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock() || !result_) return std::nullopt;
  std::optional<BackEndResult> r = std::move(result_);
  result_.reset();
  return r;
}

void AsyncBackEnd::clear() {
  std::lock_guard<std::mutex> lock(mutex_);
  clear_ = true;
  job_.reset();
  result_.reset();
}

void AsyncBackEnd::wait_idle() {
  std::unique_lock<std::mutex> lock(mutex_);
  idle_.wait(lock, [this] { return !busy_ && !job_; });
}

void AsyncBackEnd::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait(lock, [this] { return stop_ || job_.has_value(); });
    if (stop_) return;
    BackEndJob job = std::move(*job_);
    job_.reset();
    busy_ = true;
    const bool clear = std::exchange(clear_, false);
    lock.unlock();
    if (clear) window_.clear();
    BackEndResult r = run_back_end_job(window_, job);
    lock.lock();
    busy_ = false;
    if (clear_) {
      window_.clear();  // cleared while solving: the result belongs to the old map
      clear_ = false;
    } else {
      result_ = std::move(r);
    }
    idle_.notify_all();
  }
}

}  // namespace apace

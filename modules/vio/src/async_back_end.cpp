// The VO's back end on its own thread (see async_back_end.hpp).
#include "apace/vio/async_back_end.hpp"

#include <utility>

namespace apace {

AsyncBackEnd::AsyncBackEnd(SlidingWindowBa window, bool own_thread) : window_(std::move(window)) {
  if (own_thread) own_thread_.emplace(*this);
}

AsyncBackEnd::~AsyncBackEnd() { own_thread_.reset(); }  // stopped and joined before the members go

void AsyncBackEnd::stop() noexcept {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_one();
}

bool AsyncBackEnd::post(BackEndJob& job) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (busy_ || has_job_ || result_) {  // a job posted before the result is applied would carry the uncorrected map
      ++dropped_;
      return false;
    }
    std::swap(job_, job);
    has_job_ = true;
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
  has_job_ = false;
  result_.reset();
}

void AsyncBackEnd::wait_idle() {
  std::unique_lock<std::mutex> lock(mutex_);
  idle_.wait(lock, [this] { return !busy_ && !has_job_; });
}

void AsyncBackEnd::serve() noexcept {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait(lock, [this] { return stop_ || has_job_; });
    if (stop_) return;
    std::swap(running_, job_);
    has_job_ = false;
    busy_ = true;
    const bool clear = std::exchange(clear_, false);
    lock.unlock();
    if (clear) window_.clear();
    BackEndResult r = run_back_end_job(window_, running_);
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

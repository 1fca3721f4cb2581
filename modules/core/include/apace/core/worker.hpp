#pragma once
// Work a module does beside its caller's loop, on a thread its host owns: a node runner
// (rt/node_runner.hpp: the thread is named, scheduled from the schedule table and joined
// when the loop ends) or, for a module used on its own, a WorkerThread. serve() runs on that
// thread until stop() (from any thread) makes it return.
#include <thread>

namespace apace {

class Worker {
 public:
  virtual void serve() noexcept = 0;
  virtual void stop() noexcept = 0;

 protected:
  ~Worker() = default;
};

// One thread serving one worker: started here, stopped and joined at destruction (RAII).
class WorkerThread {
 public:
  explicit WorkerThread(Worker& worker) : worker_(worker), thread_([&worker] { worker.serve(); }) {}
  ~WorkerThread() {
    worker_.stop();
    thread_.join();
  }
  WorkerThread(const WorkerThread&) = delete;
  WorkerThread& operator=(const WorkerThread&) = delete;

 private:
  Worker& worker_;
  std::thread thread_;
};

}  // namespace apace

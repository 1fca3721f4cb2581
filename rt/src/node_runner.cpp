#include "apace/rt/node_runner.hpp"

#include <pthread.h>

#include <sstream>
#include <thread>
#include <vector>

namespace apace::rt {

namespace {

// What the loop body needs besides the node; touched by the loop thread only.
struct LoopState {
  Publication<msg::LoopStatus>* status_pub = nullptr;
  msg::LoopStatus status{};
  std::uint64_t status_seq = 0, status_period_ns = 0, next_status_ns = 0, end_ns = 0, steps = 0;
  StepHook* hook = nullptr;
};

void publish_status(std::string_view name, std::string_view loop_name, const ClockedLoop& loop, const Node& node,
                    std::uint64_t now_ns, LoopState& s) noexcept {
  s.next_status_ns += s.status_period_ns;
  fill_loop_status(s.status, name, loop_name, ++s.status_seq, now_ns, loop, node.dropped_messages(),
                   node.main_writes());
  s.status_pub->write(s.status);
}

int run_loop(std::string_view name, const NodeContext& ctx, ClockedLoop& loop, Node& node,
             Publication<msg::LoopStatus>& status_pub, const std::atomic<bool>& stop, StepHook* hook) {
  LoopState s;
  s.hook = hook;
  s.status_pub = &status_pub;
  s.status_period_ns = static_cast<std::uint64_t>(ctx.config().status_period_s * 1e9);
  s.next_status_ns = loop.now_ns() + s.status_period_ns;
  s.end_ns = loop.stop_time_ns(ctx.options().duration_s);
  std::atomic<bool> done{false};
  auto body = [&](std::uint64_t now_ns) noexcept {
    if (stop.load(std::memory_order_relaxed) || (s.end_ns != 0 && now_ns >= s.end_ns)) {
      done.store(true, std::memory_order_relaxed);
      return;
    }
    if (s.hook) s.hook->before_step(s.steps);
    if (now_ns >= s.next_status_ns) publish_status(name, ctx.loop_name(), loop, node, now_ns, s);
    if (node.step(now_ns) == StepResult::kStop) done.store(true, std::memory_order_relaxed);
    if (s.hook) s.hook->after_step(s.steps);
    ++s.steps;
  };
  // The loop checks `done` (set inside the body) as its stop flag.
  auto r = loop.run(body, done);
  int code = 0;
  if (!r) {
    log_line(name, "error", r.error().text());
    code = 1;
  }
  if (!loop.failure().empty()) {
    log_line(name, "error", loop.failure());
    code = 1;
  }
  return code;
}

void write_summary(std::string_view name, const NodeContext& ctx, const ClockedLoop& loop, const Node& node) {
  std::ostringstream extra;
  node.summarize(extra);
  extra << (extra.tellp() > 0 ? "," : "") << "\"dds_errors\":" << ctx.dds_errors();
  auto path = write_histograms(ctx.config().log_dir, name, ctx.loop_name(), loop.stats(), extra.str());
  if (path)
    log_line(name, "info", "histograms: " + *path);
  else
    log_line(name, "warn", path.error().message);
  log_line(name, "info", "stopped: " + extra.str());
}

// The node's workers, each on a thread of its own for the loop's lifetime (RAII: stopped and
// joined at destruction, before the node finishes).
class WorkerThreads {
 public:
  WorkerThreads(std::string_view process, const NodeContext& ctx) {
    for (const auto& entry : ctx.workers()) {
      const std::string& thread = entry.first;
      Worker* worker = entry.second;
      workers_.push_back(worker);
      threads_.emplace_back([process, &ctx, &thread, worker] {
        pthread_setname_np(pthread_self(), thread.substr(0, 15).c_str());
        apply_schedule_entry(process, thread, ctx.config());
        worker->serve();
      });
      log_line(process, "info", "worker thread " + thread + " started");
    }
  }
  ~WorkerThreads() {
    for (Worker* w : workers_) w->stop();
    for (auto& t : threads_) t.join();
  }
  WorkerThreads(const WorkerThreads&) = delete;
  WorkerThreads& operator=(const WorkerThreads&) = delete;

 private:
  std::vector<Worker*> workers_;
  std::vector<std::thread> threads_;
};

Result<ClockedLoop> make_loop(std::string_view name, const NodeContext& ctx, const std::atomic<bool>& stop) {
  ClockSettings clock = ctx.config().clock;
  if (ctx.monotonic_only()) clock.source = "monotonic";
  return ClockedLoop::create(ctx.participant(), name, ctx.period_ns(), clock, stop);
}

}  // namespace

int run_node(std::string_view name, const CommonOptions& options, const NodeFactory& make_node, StepHook* hook) {
  const LogDrain log_drain;  // first: log lines leave from its thread (rt_log.hpp)
  // Then: a SIGTERM during a long start-up (world build, renderer) ends the process cleanly.
  const auto& stop = install_stop_signals();
  auto cfg = load_with_overrides(options);
  if (log_failure(name, cfg)) return 2;
  auto transport = open_transport(name, *cfg);
  if (log_failure(name, transport)) return 1;
  NodeContext ctx(name, options, *cfg, transport->participant);
  auto status_pub = ctx.advertise<msg::LoopStatus>();
  if (log_failure(name, status_pub)) return 1;
  // After the transport, so destroyed before it.
  const std::unique_ptr<Node> node = make_node();
  if (auto s = node->configure(ctx); !s) {
    log_line(name, "error", s.error().message);
    return s.error().exit_code;
  }
  auto loop = make_loop(name, ctx, stop);
  if (log_failure(name, loop)) return 1;
  if (log_failure(name, node->bind(*loop))) return 1;
  int loop_code = 0;
  {
    const WorkerThreads workers(name, ctx);
    apply_schedule_entry(name, ctx.loop_name(), *cfg);
    loop_code = run_loop(name, ctx, *loop, *node, *status_pub, stop, hook);
  }
  const int node_code = node->finish();
  write_summary(name, ctx, *loop, *node);
  return loop_code != 0 ? loop_code : node_code;
}

}  // namespace apace::rt

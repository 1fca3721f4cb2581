// The node runner (rt/node_runner.hpp) with a node of the test's own, in this process: the exit
// status a failed start-up or a failed finish maps to, the loop stopping on the node's word,
// loop status on rt/apace/loop_status, the hook around every period, and the histograms file with
// the node's summary and the runner's DDS error count.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <thread>

#include "apace/rt/node_runner.hpp"
#include "rt_process_harness.hpp"
#include "rt_test_support.hpp"

namespace apace::rt::testing {
namespace {

struct Script {
  StartStatus start;         // what configure returns
  int steps_until_stop = 20;  // kStop after this many steps
  int finish_code = 0;
  Worker* worker = nullptr;  // handed to the runner in configure
};

// Serves until stopped; records that it ran on a thread of its own, beside the loop.
class RecordingWorker final : public Worker {
 public:
  void serve() noexcept override {
    thread = std::this_thread::get_id();
    served.store(true);
    while (!stopped.load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    returned.store(true);
  }
  void stop() noexcept override { stopped.store(true); }
  std::atomic<bool> served{false}, stopped{false}, returned{false};
  std::thread::id thread;
};

// What a scripted node saw; it outlives the node (the runner destroys the node before it returns).
struct Seen {
  bool created = false, configured = false, destroyed = false, worker_returned_before_finish = false;
  std::thread::id loop_thread;
  int steps = 0;
  std::uint64_t last_now_ns = 0;
};

class ScriptedNode final : public Node {
 public:
  ScriptedNode(Script script, Seen& seen) : script_(std::move(script)), seen_(seen) { seen_.created = true; }
  ~ScriptedNode() override { seen_.destroyed = true; }
  StartStatus configure(NodeContext& ctx) override {
    seen_.configured = true;
    if (!script_.start) return script_.start;
    ctx.set_period_ns(5'000'000);
    ctx.set_loop_name("scripted");
    auto pub = ctx.advertise<msg::Odometry>();
    if (!pub) return cannot_start(pub.error().message);
    pub_.emplace(std::move(*pub));
    if (script_.worker) ctx.add_worker("scripted_worker", *script_.worker);
    return {};
  }
  StepResult step(std::uint64_t now_ns) noexcept override {
    seen_.last_now_ns = now_ns;
    seen_.loop_thread = std::this_thread::get_id();
    return ++seen_.steps >= script_.steps_until_stop ? StepResult::kStop : StepResult::kContinue;
  }
  int finish() override {
    seen_.worker_returned_before_finish =
        script_.worker && static_cast<RecordingWorker*>(script_.worker)->returned.load();
    return script_.finish_code;
  }
  void summarize(std::ostream& json) const override { json << "\"steps\":" << seen_.steps; }
  WriteCounters main_writes() const noexcept override { return pub_->counters(); }

 private:
  Script script_;
  Seen& seen_;
  std::optional<Publication<msg::Odometry>> pub_;
};

class CountingHook final : public StepHook {
 public:
  void before_step(std::uint64_t index) noexcept override {
    in_order = in_order && index == befores && befores == afters;
    ++befores;
  }
  void after_step(std::uint64_t index) noexcept override {
    in_order = in_order && index + 1 == befores;
    ++afters;
  }
  std::uint64_t befores = 0, afters = 0;
  bool in_order = true;
};

NodeFactory scripted(Script script, Seen& seen) {
  return [script = std::move(script), &seen] { return std::make_unique<ScriptedNode>(script, seen); };
}

CommonOptions options_for(const std::string& config) {
  CommonOptions o;
  o.config_path = config;
  return o;
}

TEST(NodeRunner, AStartUpFailureExitsWithItsStatusBeforeAnyStep) {
  ProcessHarness h;
  const std::string cfg = h.write_config(test_domain(7));
  Seen wrong_key, no_device;
  EXPECT_EQ(run_node("scripted", options_for(cfg), scripted(Script{bad_config("node: a key is wrong")}, wrong_key)), 2);
  EXPECT_TRUE(wrong_key.configured);
  EXPECT_EQ(wrong_key.steps, 0);
  EXPECT_TRUE(wrong_key.destroyed);
  EXPECT_EQ(run_node("scripted", options_for(cfg), scripted(Script{cannot_start("node: no device")}, no_device)), 1);
  EXPECT_EQ(no_device.steps, 0);
  EXPECT_FALSE(std::filesystem::exists(h.dir() / "histograms" / "scripted-scripted-histograms.json"));
}

TEST(NodeRunner, AMissingConfigExitsTwoWithoutBuildingTheNode) {
  Seen seen;
  EXPECT_EQ(run_node("scripted", options_for("/nonexistent/rt.yaml"), scripted(Script{}, seen)), 2);
  EXPECT_FALSE(seen.created);
}

TEST(NodeRunner, StepsUntilTheNodeStopsThenFinishesAndSummarizes) {
  ProcessHarness h;
  const std::uint32_t domain = test_domain(8);
  const std::string cfg = h.write_config(domain);
  auto p = Participant::create({domain, udp_config()});
  ASSERT_TRUE(p) << p.error().message;
  auto topic = Topic<msg::LoopStatus>::create(*p);
  ASSERT_TRUE(topic);
  auto reader = Reader<msg::LoopStatus>::create(*p, *topic);
  ASSERT_TRUE(reader);

  Seen node;
  CountingHook hook;
  EXPECT_EQ(run_node("scripted", options_for(cfg), scripted(Script{{}, /*steps_until_stop=*/120}, node), &hook), 0);
  EXPECT_EQ(node.steps, 120);
  EXPECT_GT(node.last_now_ns, 0u);
  EXPECT_TRUE(node.destroyed) << "the node (its readers and writers) goes before the participant";
  EXPECT_EQ(hook.befores, 120u);
  EXPECT_EQ(hook.afters, 120u);
  EXPECT_TRUE(hook.in_order);
  const std::string hist = ProcessHarness::read(h.dir() / "histograms" / "scripted-scripted-histograms.json");
  EXPECT_NE(hist.find("\"process\":\"scripted\",\"loop\":\"scripted\",\"iterations\":120,"), std::string::npos) << hist;
  EXPECT_NE(hist.find("\"steps\":120,\"dds_errors\":0}"), std::string::npos) << hist;

  // 120 periods of 5 ms with status every 0.2 s: two or three samples, this loop's.
  msg::LoopStatus st{};
  int samples = 0;
  for (int i = 0; i < 200 && samples < 2; ++i) {
    while (auto r = reader->take(st)) {
      if (!*r) break;
      ++samples;
      EXPECT_STREQ(st.process, "scripted");
      EXPECT_STREQ(st.loop, "scripted");
      EXPECT_EQ(st.period_ns, 5'000'000u);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_GE(samples, 2);
}

TEST(NodeRunner, AFailedFinishIsTheExitStatus) {
  ProcessHarness h;
  const std::string cfg = h.write_config(test_domain(9));
  Seen node;
  EXPECT_EQ(run_node("scripted", options_for(cfg), scripted(Script{{}, /*steps_until_stop=*/3, /*finish_code=*/1}, node)), 1);
  EXPECT_EQ(node.steps, 3);
  EXPECT_TRUE(std::filesystem::exists(h.dir() / "histograms" / "scripted-scripted-histograms.json"));
}

TEST(NodeRunner, WorkersRunBesideTheLoopAndAreJoinedBeforeFinish) {
  ProcessHarness h;
  const std::string cfg = h.write_config(test_domain(11));
  RecordingWorker worker;
  Seen node;
  EXPECT_EQ(run_node("scripted", options_for(cfg), scripted(Script{{}, /*steps_until_stop=*/40, /*finish_code=*/0, &worker}, node)), 0);
  EXPECT_TRUE(worker.served.load());
  EXPECT_TRUE(worker.stopped.load());
  EXPECT_TRUE(node.worker_returned_before_finish);
  EXPECT_NE(worker.thread, node.loop_thread);
  EXPECT_NE(worker.thread, std::this_thread::get_id());
}

TEST(NodeRunner, DurationEndsTheLoop) {
  ProcessHarness h;
  const std::string cfg = h.write_config(test_domain(10));
  Seen node;
  CommonOptions o = options_for(cfg);
  o.duration_s = 0.3;
  EXPECT_EQ(run_node("scripted", o, scripted(Script{{}, /*steps_until_stop=*/1'000'000}, node)), 0);
  EXPECT_GT(node.steps, 0);
  EXPECT_LT(node.steps, 1'000'000);
}

}  // namespace
}  // namespace apace::rt::testing

// The estimator's time budget per frame (issue: estimator; figures in docs/PERFORMANCE.md):
// the VO front end per pair and the back end per keyframe, p50 / p99 / max, over 70 rendered
// paper-room pairs (20 Hz, 2 m/s from the start towards the pile, stopping 0.8 m short of it,
// the yaw swinging ±0.2 rad at 0.5 Hz), the flight configuration (motion prior, 8-keyframe
// window). Arg planner:1 runs the APACE planner on the paper room in a loop on a second thread
// meanwhile: the two cores shared as in flight. Arg cv_threads:N sets OpenCV's thread pool
// (0: its default, one worker per core).
// The back end runs inline (as under lock-step), so each keyframe's solve is timed on its own.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <string>
#include <thread>
#include <vector>

#include "apace/hil/renderer.hpp"
#include "apace/planner/planner.hpp"
#include "apace/vio/stereo_vo.hpp"

namespace {

using namespace apace;

const Scenario& scene() {
  static const Scenario s = [] {
    auto r = load_scenario(std::string(APACE_SOURCE_DIR) + "/scenarios/paper_room.yaml");
    if (!r) std::abort();
    return *r;
  }();
  return s;
}

Eigen::Isometry3d body_at(int i) {
  const double t = 0.05 * i;
  Eigen::Isometry3d b = Eigen::Isometry3d::Identity();
  b.linear() = Eigen::AngleAxisd(0.2 * std::sin(M_PI * t), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  b.translation() = Eigen::Vector3d(-9 + 2.0 * t, 0, 1.3);
  return b;
}

struct Pairs {
  std::vector<cv::Mat> left, right;
};
const Pairs* rendered_pairs() {
  static const Pairs pairs = [] {
    Pairs p;
    const PinholeCamera cam = PinholeCamera::from_spec(scene().camera);
    auto r = Renderer::create(scene(), cam, RenderConfig{});
    if (!r) return p;
    Rng rng(3);
    const StereoRig rig;
    for (int i = 0; i < 70; ++i) {
      cv::Mat l, rt;
      if (!r->render(body_at(i) * rig.T_body_left(), &rng, &l, nullptr) ||
          !r->render(body_at(i) * rig.T_body_right(), &rng, &rt, nullptr))
        return Pairs{};
      p.left.push_back(l), p.right.push_back(rt);
    }
    return p;
  }();
  return pairs.left.empty() ? nullptr : &pairs;
}

void report(benchmark::State& state, const std::string& name, std::vector<double>& ms) {
  if (ms.empty()) return;
  std::sort(ms.begin(), ms.end());
  const auto at = [&](double q) { return ms[static_cast<std::size_t>(q * static_cast<double>(ms.size() - 1))]; };
  state.counters[name + "_p50_ms"] = at(0.5);
  state.counters[name + "_p99_ms"] = at(0.99);
  state.counters[name + "_max_ms"] = ms.back();
}

// A planner planning the paper room back to back until told to stop.
class PlannerLoad {
 public:
  explicit PlannerLoad(bool on) {
    if (!on) return;
    thread_ = std::thread([this] {
      static const PlanningWorld world = *build_world(scene());
      auto planner = make_planner("apace", world, PlannerConfig{});
      if (!planner) return;
      const PlanRequest req = scenario_request(scene());
      while (!stop_.load(std::memory_order_relaxed)) {
        PlanResult r = (*planner)->plan(req);
        benchmark::DoNotOptimize(r.trajectory.position.control_points().data());
        plans_.fetch_add(1, std::memory_order_relaxed);
      }
    });
  }
  ~PlannerLoad() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
  }
  int plans() const { return plans_.load(); }

 private:
  std::atomic<bool> stop_{false};
  std::atomic<int> plans_{0};
  std::thread thread_;
};

void BM_StereoVoFrameTimes(benchmark::State& state) {
  const Pairs* pairs = rendered_pairs();
  const PinholeCamera cam = PinholeCamera::from_spec(scene().camera);
  StereoVoConfig vc;
  vc.fx = cam.fx, vc.fy = cam.fy, vc.cx = cam.cx, vc.cy = cam.cy;
  auto vo = StereoVo::create(vc);
  if (!pairs || !vo) {
    state.SkipWithError("setup failed");
    return;
  }
  const StereoRig rig;
  std::vector<double> front_ms, back_ms;
  int lost = 0;
  const int cv_threads = cv::getNumThreads();
  if (state.range(1) > 0) cv::setNumThreads(static_cast<int>(state.range(1)));
  PlannerLoad load(state.range(0) != 0);
  for (auto _ : state) {
    (void)vo->reset(body_at(0) * rig.T_body_left());
    for (std::size_t i = 0; i < pairs->left.size(); ++i) {
      auto f = vo->process(pairs->left[i], pairs->right[i], 0.05 * static_cast<double>(i));
      if (!f) {
        state.SkipWithError(f.error().message.c_str());
        return;
      }
      front_ms.push_back(f->front_end_s * 1e3);
      if (f->back_end_s > 0) back_ms.push_back(f->back_end_s * 1e3);
      lost += f->lost;
    }
  }
  report(state, "front", front_ms);
  report(state, "back", back_ms);
  state.counters["keyframes_solved"] = static_cast<double>(back_ms.size());
  state.counters["lost_frames"] = lost;
  state.counters["plans_meanwhile"] = load.plans();
  cv::setNumThreads(cv_threads);
}
BENCHMARK(BM_StereoVoFrameTimes)->ArgNames({"planner", "cv_threads"})->ArgsProduct({{0, 1}, {0, 1}})->Iterations(4)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

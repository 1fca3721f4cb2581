// Renderer and VO speed on paper_room (640 x 480): one grayscale image with its depth image
// per iteration, from views along the way (target: >= 100 images/s on the dev machine), and
// one stereo VO frame.
#include <benchmark/benchmark.h>

#include <string>

#include "apace/hil/renderer.hpp"
#include "apace/vio/stereo_vo.hpp"

namespace {

using namespace apace;

const Scenario& room() {
  static const Scenario s = [] {
    auto r = load_scenario(std::string(APACE_SOURCE_DIR) + "/scenarios/paper_room.yaml");
    if (!r) std::abort();
    return *r;
  }();
  return s;
}

Eigen::Isometry3d view(int i) {
  struct V { double x, y, z, yaw; };
  // start (pile ahead), beside the grid box, close to the pile, facing the bare end wall
  static const V views[] = {{-9, 0, 1.3, 0.0}, {-5, -0.6, 1.3, -0.8}, {-2.0, -1.4, 1.3, 0.6}, {7, 0, 1.3, 0.0}};
  const V& v = views[i];
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(v.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  t.translation() = Eigen::Vector3d(v.x, v.y, v.z);
  return t * StereoRig{}.T_body_left();
}

void BM_RenderPaperRoom(benchmark::State& state) {
  RenderConfig cfg;
  cfg.parallel = state.range(1) != 0;
  auto r = Renderer::create(room(), PinholeCamera::from_spec(room().camera), cfg);
  if (!r) {
    state.SkipWithError(r.error().message.c_str());
    return;
  }
  const Eigen::Isometry3d T = view(static_cast<int>(state.range(0)));
  Rng rng(1);
  cv::Mat gray, depth;
  for (auto _ : state) {
    if (!r->render(T, &rng, &gray, &depth)) state.SkipWithError("render failed");
    benchmark::DoNotOptimize(gray.data);
  }
  state.SetItemsProcessed(state.iterations());  // images/s
}
BENCHMARK(BM_RenderPaperRoom)->ArgsProduct({{0, 1, 2, 3}, {0, 1}})->ArgNames({"view", "parallel"})->UseRealTime()->Unit(benchmark::kMillisecond);

// One VO frame (tracking + PnP) while moving slowly towards the pile.
void BM_StereoVoFrame(benchmark::State& state) {
  const PinholeCamera cam = PinholeCamera::from_spec(room().camera);
  auto r = Renderer::create(room(), cam, RenderConfig{});
  StereoVoConfig vc;
  vc.fx = cam.fx, vc.fy = cam.fy, vc.cx = cam.cx, vc.cy = cam.cy;
  auto vo = StereoVo::create(vc);
  if (!r || !vo) {
    state.SkipWithError("setup failed");
    return;
  }
  constexpr int kFrames = 64;
  std::vector<cv::Mat> left(kFrames), right(kFrames);
  Rng rng(2);
  const StereoRig rig;
  for (int i = 0; i < kFrames; ++i) {
    Eigen::Isometry3d b = Eigen::Isometry3d::Identity();
    b.translation() = Eigen::Vector3d(-9 + 0.05 * i, 0, 1.3);
    if (!r->render(b * rig.T_body_left(), &rng, &left[i], nullptr) || !r->render(b * rig.T_body_right(), &rng, &right[i], nullptr)) {
      state.SkipWithError("render failed");
      return;
    }
  }
  double t = 0;
  int i = 0;
  for (auto _ : state) {
    if (i % kFrames == 0) {
      state.PauseTiming();
      Eigen::Isometry3d b = Eigen::Isometry3d::Identity();
      b.translation() = Eigen::Vector3d(-9, 0, 1.3);
      (void)vo->reset(b * rig.T_body_left());
      state.ResumeTiming();
    }
    auto f = vo->process(left[i % kFrames], right[i % kFrames], t);
    benchmark::DoNotOptimize(f);
    t += 0.05;
    ++i;
  }
}
BENCHMARK(BM_StereoVoFrame)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();

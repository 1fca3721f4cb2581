// Renderer and VO speed on paper_room (640 x 480): one grayscale image with its depth image
// per iteration (target: >= 100 images/s per core on the dev machine), and one stereo VO frame.
//
// Views: four hand-picked ones (start, beside the grid box, close to the pile, the bare end
// wall) and the camera poses of the evaluation flights (bench/data/paper_room_flight_views.csv:
// every 5th frame of run 0 of each Table I row, plus the 30 frames closest to a box; see
// bench/README.md), each rasterised and, for comparison, ray cast (the previous algorithm).
//
// Profiling without the benchmark loop (for callgrind):
//   apace-render-bench --profile-view N --profile-images K [--reference]
// renders flight view N K times (N = -1: every flight view once per image count).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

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

Eigen::Isometry3d camera_pose(double x, double y, double z, double yaw) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  t.translation() = Eigen::Vector3d(x, y, z);
  return t * StereoRig{}.T_body_left();
}

Eigen::Isometry3d view(int i) {
  struct V { double x, y, z, yaw; };
  // start (pile ahead), beside the grid box, close to the pile, facing the bare end wall
  static const V views[] = {{-9, 0, 1.3, 0.0}, {-5, -0.6, 1.3, -0.8}, {-2.0, -1.4, 1.3, 0.6}, {7, 0, 1.3, 0.0}};
  const V& v = views[i];
  return camera_pose(v.x, v.y, v.z, v.yaw);
}

struct FlightView {
  std::string name;  // row and frame, e.g. apace_v2_f120
  Eigen::Isometry3d T_world_cam;
};

// Body position and yaw per line (level body: the flights tilt by a few degrees only).
const std::vector<FlightView>& flight_views() {
  static const std::vector<FlightView> views = [] {
    std::vector<FlightView> out;
    std::ifstream in(std::string(APACE_SOURCE_DIR) + "/bench/data/paper_room_flight_views.csv");
    std::string line;
    std::getline(in, line);  // header: name,x_m,y_m,z_m,yaw_rad
    while (std::getline(in, line)) {
      std::stringstream ss(line);
      std::string name, f;
      double v[4];
      std::getline(ss, name, ',');
      bool ok = !name.empty();
      for (double& x : v) ok = ok && std::getline(ss, f, ',') && (x = std::strtod(f.c_str(), nullptr), true);
      if (ok) out.push_back({name, camera_pose(v[0], v[1], v[2], v[3])});
    }
    return out;
  }();
  return views;
}

Renderer make_renderer(bool parallel, bool reference) {
  RenderConfig cfg;
  cfg.parallel = parallel;
  cfg.ray_cast_reference = reference;
  auto r = Renderer::create(room(), PinholeCamera::from_spec(room().camera), cfg);
  if (!r) std::abort();
  return std::move(*r);
}

void render_loop(benchmark::State& state, const Renderer& r, const Eigen::Isometry3d& T) {
  Rng rng(1);
  cv::Mat gray, depth;
  for (auto _ : state) {
    if (!r.render(T, &rng, &gray, &depth)) state.SkipWithError("render failed");
    benchmark::DoNotOptimize(gray.data);
  }
  state.SetItemsProcessed(state.iterations());  // images/s
}

void BM_RenderPaperRoom(benchmark::State& state) {
  const Renderer r = make_renderer(state.range(1) != 0, state.range(2) != 0);
  render_loop(state, r, view(static_cast<int>(state.range(0))));
}
BENCHMARK(BM_RenderPaperRoom)
    ->ArgsProduct({{0, 1, 2, 3}, {0, 1}, {0, 1}})
    ->ArgNames({"view", "parallel", "reference"})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// All flight views round robin: the mean rate over a flight.
void BM_RenderFlights(benchmark::State& state) {
  const Renderer r = make_renderer(false, state.range(0) != 0);
  const auto& views = flight_views();
  if (views.empty()) {
    state.SkipWithError("no flight views");
    return;
  }
  Rng rng(1);
  cv::Mat gray, depth;
  std::size_t i = 0;
  for (auto _ : state) {
    if (!r.render(views[i++ % views.size()].T_world_cam, &rng, &gray, &depth)) state.SkipWithError("render failed");
    benchmark::DoNotOptimize(gray.data);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RenderFlights)->ArgName("reference")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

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

// --profile-view N --profile-images K [--reference]: K renders of flight view N (all views
// when N < 0), no benchmark loop. Returns false when the flags are absent.
bool profile(int argc, char** argv, int* rc) {
  int view_index = -2, images = 1;
  bool reference = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--profile-view") == 0 && i + 1 < argc) view_index = std::atoi(argv[++i]);
    else if (std::strcmp(argv[i], "--profile-images") == 0 && i + 1 < argc) images = std::atoi(argv[++i]);
    else if (std::strcmp(argv[i], "--reference") == 0) reference = true;
  }
  if (view_index == -2) return false;
  const auto& views = flight_views();
  if (view_index >= static_cast<int>(views.size()) || images < 0) {
    std::fprintf(stderr, "apace-render-bench: --profile-view 0..%zu (or -1), --profile-images >= 0\n", views.size() - 1);
    *rc = 1;
    return true;
  }
  const Renderer r = make_renderer(false, reference);
  Rng rng(1);
  cv::Mat gray, depth;
  for (int k = 0; k < images; ++k) {
    for (int v = 0; v < static_cast<int>(views.size()); ++v) {
      if (view_index >= 0 && v != view_index) continue;
      if (!r.render(views[v].T_world_cam, &rng, &gray, &depth)) *rc = 1;
    }
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  int rc = 0;
  if (profile(argc, argv, &rc)) return rc;
  // One benchmark per flight view, both renderers.
  for (int reference = 0; reference <= 1; ++reference) {
    const auto& views = flight_views();
    for (std::size_t i = 0; i < views.size(); ++i) {
      const std::string name = std::string("BM_RenderFlightView/") + (reference ? "reference/" : "raster/") + views[i].name;
      benchmark::RegisterBenchmark(name.c_str(), [i, reference](benchmark::State& st) {
        static const Renderer fast = make_renderer(false, false);
        static const Renderer ref = make_renderer(false, true);
        render_loop(st, reference ? ref : fast, flight_views()[i].T_world_cam);
      })
          ->Unit(benchmark::kMillisecond)
          ->MinTime(0.1)
          // On the shared machine the least loaded repetition is the closest to the per-core cost.
          ->ComputeStatistics("min", [](const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); });
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

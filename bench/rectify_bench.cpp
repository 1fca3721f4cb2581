// Rectification of a raw 640x480 stereo pair (modules/vio StereoRectifier, the example raw
// calibration config/camera_calibration_raw_example.yaml): the per-pair cv::remap of both
// images with fixed-point maps, with OpenCV's default thread count and with one thread, and
// the start-up cost of computing the maps.
#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>

#include "apace/vio/camera_calibration.hpp"
#include "apace/vio/stereo_rectification.hpp"

namespace {

const std::string kRawExample = std::string(APACE_SOURCE_DIR) + "/config/camera_calibration_raw_example.yaml";

// Arg: OpenCV threads (0: OpenCV's default).
void BM_RectifyPair640x480(benchmark::State& state) {
  auto cal = apace::load_stereo_calibration(kRawExample);
  if (!cal) return state.SkipWithError(cal.error().message.c_str());
  auto rect = apace::StereoRectifier::create(*cal);
  if (!rect) return state.SkipWithError(rect.error().message.c_str());
  const int default_threads = cv::getNumThreads();
  if (state.range(0) > 0) cv::setNumThreads(static_cast<int>(state.range(0)));
  cv::Mat l(480, 640, CV_8UC1), r(480, 640, CV_8UC1), ol, orr;
  cv::randu(l, 0, 255);
  cv::randu(r, 0, 255);
  (void)rect->rectify(l, r, ol, orr);
  for (auto _ : state) {
    auto s = rect->rectify(l, r, ol, orr);
    benchmark::DoNotOptimize(s);
    benchmark::DoNotOptimize(ol.data);
  }
  state.counters["threads"] = cv::getNumThreads();
  cv::setNumThreads(default_threads);
}
BENCHMARK(BM_RectifyPair640x480)->ArgName("threads")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_RectifierCreate(benchmark::State& state) {
  auto cal = apace::load_stereo_calibration(kRawExample);
  if (!cal) return state.SkipWithError(cal.error().message.c_str());
  for (auto _ : state) {
    auto rect = apace::StereoRectifier::create(*cal);
    benchmark::DoNotOptimize(rect);
  }
}
BENCHMARK(BM_RectifierCreate)->Unit(benchmark::kMillisecond);

}  // namespace

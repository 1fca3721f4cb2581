// The back end's solve per keyframe (docs/PERFORMANCE.md, issue: estimator): a sliding window
// of 8 keyframes over a synthetic 1.5 m/s flight (tests/support/imu_trajectory.hpp, 24
// keyframes 0.2 s apart, 600 landmarks of which ~150-250 in view, 1 px pixel noise, stereo on
// a third of the observations), each keyframe added at a front-end-like first estimate (2 cm,
// 0.5 deg off; landmarks 4 cm off) and solved, as StereoVo's back end does. Args: cov (the
// newest keyframe's covariance after each solve) and imu (the preintegration between
// keyframes fused, with a D435i-class noise). Counters: solve time p50 / p99 / max.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <random>
#include <vector>

#include "apace/vio/imu_sample_buffer.hpp"
#include "apace/vio/sliding_window_ba.hpp"
#include "support/imu_trajectory.hpp"

namespace {

using namespace apace;

const StereoIntrinsics kCam{343.2, 442.1, 319.5, 239.5, 0.05};
constexpr int kKeyframes = 24;
constexpr double kKeyframeDt = 0.2;

double keyframe_time(int k) { return 0.2 + kKeyframeDt * k; }
Eigen::Isometry3d camera_at(double t) { return testing::body_pose(t) * testing::forward_camera_in_body(); }

struct Flight {
  std::unordered_map<std::int64_t, Eigen::Vector3d> points, first_estimates;
  std::vector<std::vector<BaObservation>> observations;
  std::vector<Eigen::Isometry3d> first_poses;
  ImuSampleBuffer imu{8192};
};

std::vector<BaObservation> observe(const Flight& f, const Eigen::Isometry3d& T_wc, int k, std::mt19937& rng) {
  std::normal_distribution<double> px(0.0, 1.0);
  const Eigen::Isometry3d T_cw = T_wc.inverse();
  std::vector<BaObservation> obs;
  for (const auto& [id, p] : f.points) {
    const Eigen::Vector3d pc = T_cw * p;
    if (pc.z() < 0.5 || pc.z() > 8.0) continue;
    const double u = kCam.fx * pc.x() / pc.z() + kCam.cx, v = kCam.fy * pc.y() / pc.z() + kCam.cy;
    if (u < 0 || v < 0 || u > 639 || v > 479) continue;
    BaObservation o;
    o.landmark_id = id;
    o.uv_left = {u + px(rng), v + px(rng)};
    if ((id + k) % 3 == 0) o.u_right = kCam.fx * (pc.x() - kCam.baseline_m) / pc.z() + kCam.cx + px(rng);
    obs.push_back(o);
  }
  return obs;
}

const Flight& flight() {
  static const Flight f = [] {
    Flight g;
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> x(1.0, 16.0), y(-4.0, 4.0), z(0.2, 3.0);
    std::normal_distribution<double> n(0.0, 1.0);
    for (std::int64_t id = 0; id < 600; ++id) {
      g.points[id] = Eigen::Vector3d(x(rng), y(rng), z(rng));
      g.first_estimates[id] = g.points[id] + 0.04 * Eigen::Vector3d(n(rng), n(rng), n(rng));
    }
    for (int k = 0; k < kKeyframes; ++k) {
      const Eigen::Isometry3d truth = camera_at(keyframe_time(k));
      g.observations.push_back(observe(g, truth, k, rng));
      Eigen::Isometry3d first = truth;
      first.translation() += 0.02 * Eigen::Vector3d(n(rng), n(rng), n(rng));
      const Eigen::Vector3d w = 0.0087 * Eigen::Vector3d(n(rng), n(rng), n(rng));
      first.linear() = first.linear() * Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
      g.first_poses.push_back(first);
    }
    for (const auto& s : testing::imu_samples(0.0, keyframe_time(kKeyframes - 1) + 0.1, 400.0, {}, 2.0e-3, 2.5e-4, 5))
      if (!g.imu.add(s.t, s.accel, s.gyro)) std::abort();
    return g;
  }();
  return f;
}

void report(benchmark::State& state, std::vector<double>& ms) {
  if (ms.empty()) return;
  std::sort(ms.begin(), ms.end());
  const auto at = [&](double q) { return ms[static_cast<std::size_t>(q * static_cast<double>(ms.size() - 1))]; };
  state.counters["solve_p50_ms"] = at(0.5);
  state.counters["solve_p99_ms"] = at(0.99);
  state.counters["solve_max_ms"] = ms.back();
}

void BM_SlidingWindowBa(benchmark::State& state) {
  const Flight& f = flight();
  BaConfig config;
  config.covariance = state.range(0) != 0;
  const bool imu = state.range(1) != 0;
  config.imu.extrinsics = {testing::forward_camera_in_body().linear(), testing::forward_camera_in_body().translation()};
  std::vector<double> ms;
  int unusable = 0;
  double iterations = 0, residual_blocks = 0;
  for (auto _ : state) {
    auto ba = SlidingWindowBa::create(config, kCam);
    if (!ba) {
      state.SkipWithError("create failed");
      return;
    }
    for (int k = 0; k < kKeyframes; ++k) {
      KeyframeImu motion;
      motion.velocity_world_mps = testing::body_velocity(keyframe_time(k)) + Eigen::Vector3d(0.1, -0.1, 0.05);
      if (k > 0) {
        motion.previous_keyframe_id = k - 1;
        motion.from_previous = f.imu.preintegrate(keyframe_time(k - 1), keyframe_time(k), config.imu.noise, {});
      }
      const auto t0 = std::chrono::steady_clock::now();
      ba->add_keyframe(k, f.first_poses[k], f.observations[k], f.first_estimates, imu ? &motion : nullptr);
      const BaSummary s = ba->solve();
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      unusable += s.usable ? 0 : 1;
      iterations += s.iterations, residual_blocks += s.residual_blocks;
    }
  }
  report(state, ms);
  state.counters["unusable_solves"] = unusable;  // the first keyframe of each pass: nothing to solve
  state.counters["mean_iterations"] = iterations / static_cast<double>(ms.size());
  state.counters["mean_residual_blocks"] = residual_blocks / static_cast<double>(ms.size());
}
BENCHMARK(BM_SlidingWindowBa)->ArgNames({"cov", "imu"})->ArgsProduct({{0, 1}, {0, 1}})->Iterations(3)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

// Sliding-window bundle adjustment (see sliding_window_ba.hpp).
#include "apace/vio/sliding_window_ba.hpp"

#include <ceres/ceres.h>

#include <cmath>
#include <memory>
#include <string>
#include <unordered_set>

namespace apace {
namespace {

// Left-camera pixel (and, with stereo, the right camera's column) of a map point seen from a
// world -> camera pose; residuals in pixels.
template <bool kStereo>
struct ReprojectionCost {
  StereoIntrinsics k;
  double u, v, u_right;

  template <typename T>
  bool operator()(const T* q_cw, const T* t_cw, const T* p_world, T* r) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q(q_cw);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> t(t_cw), p(p_world);
    const Eigen::Matrix<T, 3, 1> pc = q * p + t;
    if (!(pc.z() > T(1e-6))) return false;
    const T inv_z = T(1.0) / pc.z();
    r[0] = T(k.fx) * pc.x() * inv_z + T(k.cx) - T(u);
    r[1] = T(k.fy) * pc.y() * inv_z + T(k.cy) - T(v);
    if constexpr (kStereo) r[2] = T(k.fx) * (pc.x() - T(k.baseline_m)) * inv_z + T(k.cx) - T(u_right);
    return true;
  }
};

ceres::CostFunction* make_cost(const StereoIntrinsics& k, const BaObservation& o) {
  if (std::isfinite(o.u_right)) {
    return new ceres::AutoDiffCostFunction<ReprojectionCost<true>, 3, 4, 3, 3>(
        new ReprojectionCost<true>{k, o.uv_left.x(), o.uv_left.y(), o.u_right});
  }
  return new ceres::AutoDiffCostFunction<ReprojectionCost<false>, 2, 4, 3, 3>(
      new ReprojectionCost<false>{k, o.uv_left.x(), o.uv_left.y(), 0.0});
}

}  // namespace

Status BaConfig::validate() const {
  const auto bad = [](const std::string& what) { return make_error(ErrorCode::kInvalidArgument, "ba: " + what); };
  if (window_keyframes < 2 || window_keyframes > 64) return bad("window_keyframes must be in [2, 64]");
  if (max_iterations < 1 || max_iterations > 100) return bad("max_iterations must be in [1, 100]");
  if (!(huber_px > 0) || !std::isfinite(huber_px)) return bad("huber_px must be > 0");
  if (!(min_depth_m > 0) || !std::isfinite(min_depth_m)) return bad("min_depth_m must be > 0");
  return {};
}

Result<SlidingWindowBa> SlidingWindowBa::create(const BaConfig& config, const StereoIntrinsics& camera) {
  if (auto s = config.validate(); !s) return make_error(s.error().code, s.error().message);
  if (!(camera.fx > 0) || !(camera.fy > 0) || !(camera.baseline_m > 0) || !std::isfinite(camera.cx) ||
      !std::isfinite(camera.cy)) {
    return make_error(ErrorCode::kInvalidArgument, "ba: intrinsics and baseline must be positive and finite");
  }
  SlidingWindowBa ba;
  ba.config_ = config;
  ba.camera_ = camera;
  return ba;
}

void SlidingWindowBa::clear() {
  window_.clear();
  landmarks_.clear();
}

void SlidingWindowBa::add_keyframe(std::int64_t keyframe_id, const Eigen::Isometry3d& T_world_cam,
                                   const std::vector<BaObservation>& observations,
                                   const std::unordered_map<std::int64_t, Eigen::Vector3d>& landmarks_world) {
  const Eigen::Isometry3d T_cw = T_world_cam.inverse();
  Keyframe kf{keyframe_id, Eigen::Quaterniond(T_cw.linear()).normalized(), T_cw.translation(), {}};
  for (const BaObservation& o : observations) {
    if (!landmarks_.count(o.landmark_id)) {
      const auto it = landmarks_world.find(o.landmark_id);
      if (it == landmarks_world.end() || !it->second.allFinite()) continue;
      landmarks_.emplace(o.landmark_id, it->second);
    }
    kf.observations.push_back(o);
  }
  window_.push_back(std::move(kf));
  while (static_cast<int>(window_.size()) > config_.window_keyframes) window_.pop_front();
  drop_unobserved_landmarks();
}

void SlidingWindowBa::drop_unobserved_landmarks() {
  std::unordered_set<std::int64_t> seen;
  for (const Keyframe& kf : window_)
    for (const BaObservation& o : kf.observations) seen.insert(o.landmark_id);
  for (auto it = landmarks_.begin(); it != landmarks_.end();) it = seen.count(it->first) ? std::next(it) : landmarks_.erase(it);
}

BaSummary SlidingWindowBa::solve() {
  BaSummary out;
  out.keyframes = static_cast<int>(window_.size());
  if (window_.size() < 2) return out;
  // A landmark is placed by two observations, or one with a stereo match.
  std::unordered_map<std::int64_t, int> weight;
  for (const Keyframe& kf : window_)
    for (const BaObservation& o : kf.observations) weight[o.landmark_id] += std::isfinite(o.u_right) ? 2 : 1;
  ceres::Problem problem;
  ceres::LossFunction* loss = new ceres::HuberLoss(config_.huber_px);  // owned by the problem
  std::unordered_set<std::int64_t> added;
  for (Keyframe& kf : window_) {
    problem.AddParameterBlock(kf.q_cw.coeffs().data(), 4, new ceres::EigenQuaternionManifold);
    problem.AddParameterBlock(kf.t_cw.data(), 3);
    for (const BaObservation& o : kf.observations) {
      if (weight[o.landmark_id] < 2) continue;
      Eigen::Vector3d& p = landmarks_.at(o.landmark_id);
      if ((kf.q_cw * p + kf.t_cw).z() < config_.min_depth_m) continue;
      problem.AddResidualBlock(make_cost(camera_, o), loss, kf.q_cw.coeffs().data(), kf.t_cw.data(), p.data());
      added.insert(o.landmark_id);
      ++out.residual_blocks;
    }
  }
  out.landmarks = static_cast<int>(added.size());
  if (out.residual_blocks == 0) return out;
  problem.SetParameterBlockConstant(window_.front().q_cw.coeffs().data());
  problem.SetParameterBlockConstant(window_.front().t_cw.data());
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_SCHUR;
  options.max_num_iterations = config_.max_iterations;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  for (Keyframe& kf : window_) kf.q_cw.normalize();
  out.iterations = static_cast<int>(summary.iterations.size());
  out.initial_cost = summary.initial_cost;
  out.final_cost = summary.final_cost;
  out.usable = summary.IsSolutionUsable();
  return out;
}

bool SlidingWindowBa::keyframe_pose(std::int64_t keyframe_id, Eigen::Isometry3d* T_world_cam) const {
  for (const Keyframe& kf : window_) {
    if (kf.id != keyframe_id) continue;
    Eigen::Isometry3d T_cw = Eigen::Isometry3d::Identity();
    T_cw.linear() = kf.q_cw.toRotationMatrix();
    T_cw.translation() = kf.t_cw;
    *T_world_cam = T_cw.inverse();
    return true;
  }
  return false;
}

bool SlidingWindowBa::landmark(std::int64_t landmark_id, Eigen::Vector3d* p_world) const {
  const auto it = landmarks_.find(landmark_id);
  if (it == landmarks_.end()) return false;
  *p_world = it->second;
  return true;
}

}  // namespace apace

// Sliding-window bundle adjustment (see sliding_window_ba.hpp).
#include "apace/vio/sliding_window_ba.hpp"

#include <ceres/ceres.h>

#include <algorithm>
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

// Fewer prior directions than a pose has cannot hold the gauge.
constexpr int kMinPriorRank = 6;

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

// d(camera centre in the world, world-frame rotation) / d(q_cw tangent, t_cw). The
// EigenQuaternionManifold's Plus is q' = [cos|d|, sin|d| d/|d|] * q: R_cw' = Exp(2 d) R_cw,
// so R_wc' = Exp(-2 R_wc d) R_wc and c' = c - 2 R_wc [t]x d - R_wc dt.
Eigen::Matrix<double, 6, 6> world_pose_jacobian(const Eigen::Quaterniond& q_cw, const Eigen::Vector3d& t_cw) {
  const Eigen::Matrix3d R_wc = q_cw.toRotationMatrix().transpose();
  Eigen::Matrix<double, 6, 6> G = Eigen::Matrix<double, 6, 6>::Zero();
  G.block<3, 3>(0, 0) = -2.0 * R_wc * skew(t_cw);
  G.block<3, 3>(0, 3) = -R_wc;
  G.block<3, 3>(3, 0) = -2.0 * R_wc;
  return G;
}

}  // namespace

// The terms of one solve (cost functions owned by its ceres::Problem) and its landmark blocks
// in the order they were added.
struct SlidingWindowBa::SolveTerms {
  std::vector<LinearTerm> terms;
  std::vector<std::int64_t> landmark_ids;
  std::unordered_set<std::int64_t> prior_ids;
  std::vector<std::pair<double*, int>> motion_blocks;  // velocities and biases in the IMU terms (block, size)
};

Status BaImuConfig::validate() const {
  const auto bad = [](const std::string& what) { return make_error(ErrorCode::kInvalidArgument, "ba.imu: " + what); };
  if (auto s = noise.validate(); !s) return bad(s.error().message);
  const auto positive = [](double x) { return x > 0 && std::isfinite(x); };
  if (!positive(accel_bias_walk_mps3_per_sqrt_hz)) return bad("accel_bias_walk_mps3_per_sqrt_hz must be > 0");
  if (!positive(gyro_bias_walk_radps2_per_sqrt_hz)) return bad("gyro_bias_walk_radps2_per_sqrt_hz must be > 0");
  if (!positive(accel_bias_sigma_mps2)) return bad("accel_bias_sigma_mps2 must be > 0");
  if (!positive(gyro_bias_sigma_radps)) return bad("gyro_bias_sigma_radps must be > 0");
  if (!gravity_world_mps2.allFinite()) return bad("gravity_world_mps2 must be finite");
  const Eigen::Matrix3d& R = extrinsics.R_body_cam;
  if (!R.allFinite() || (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0)
    return bad("extrinsics.R_body_cam must be a rotation");
  if (!extrinsics.p_body_cam_m.allFinite()) return bad("extrinsics.p_body_cam_m must be finite");
  return {};
}

Status BaConfig::validate() const {
  const auto bad = [](const std::string& what) { return make_error(ErrorCode::kInvalidArgument, "ba: " + what); };
  if (window_keyframes < 2 || window_keyframes > 64) return bad("window_keyframes must be in [2, 64]");
  if (max_iterations < 1 || max_iterations > 100) return bad("max_iterations must be in [1, 100]");
  if (!(huber_px > 0) || !std::isfinite(huber_px)) return bad("huber_px must be > 0");
  if (!(min_depth_m > 0) || !std::isfinite(min_depth_m)) return bad("min_depth_m must be > 0");
  if (max_prior_landmarks < 3 || max_prior_landmarks > 100000) return bad("max_prior_landmarks must be in [3, 100000]");
  return imu.validate();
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
  prior_.reset();
}

void SlidingWindowBa::add_keyframe(std::int64_t keyframe_id, const Eigen::Isometry3d& T_world_cam,
                                   const std::vector<BaObservation>& observations,
                                   const std::unordered_map<std::int64_t, Eigen::Vector3d>& landmarks_world,
                                   const KeyframeImu* imu) {
  const Eigen::Isometry3d T_cw = T_world_cam.inverse();
  Keyframe kf;
  kf.id = keyframe_id;
  kf.q_cw = Eigen::Quaterniond(T_cw.linear()).normalized();
  kf.t_cw = T_cw.translation();
  if (imu && imu->velocity_world_mps.allFinite()) {
    kf.has_motion = true;
    kf.v_w = imu->velocity_world_mps;
    if (!window_.empty() && window_.back().has_motion) kf.bias = window_.back().bias;
    if (imu->from_previous && !window_.empty() && window_.back().id == imu->previous_keyframe_id) {
      kf.imu_previous_id = imu->previous_keyframe_id;
      kf.imu_from_previous = imu->from_previous;
    }
  }
  for (const BaObservation& o : observations) {
    if (!landmarks_.count(o.landmark_id)) {
      const auto it = landmarks_world.find(o.landmark_id);
      if (it == landmarks_world.end() || !it->second.allFinite()) continue;
      landmarks_.emplace(o.landmark_id, it->second);
    }
    kf.observations.push_back(o);
  }
  window_.push_back(std::move(kf));
  // Marginalizing, the window keeps one keyframe more until solve() has estimated the new one
  // (the oldest is then marginalized at that solution); a second add without a solve
  // marginalizes at the last one.
  const int keep = config_.window_keyframes + (config_.marginalize ? 1 : 0);
  while (static_cast<int>(window_.size()) > keep) {
    if (config_.marginalize) marginalize_oldest(window_.size() - 1);
    window_.pop_front();
  }
  drop_unobserved_landmarks();
}

void SlidingWindowBa::drop_unobserved_landmarks() {
  std::unordered_set<std::int64_t> seen;
  for (const Keyframe& kf : window_)
    for (const BaObservation& o : kf.observations) seen.insert(o.landmark_id);
  for (auto it = landmarks_.begin(); it != landmarks_.end();) it = seen.count(it->first) ? std::next(it) : landmarks_.erase(it);
}

// A landmark is placed (weight >= 2) by two observations, one with a stereo match, or a prior;
// counted over the oldest `keyframes` of the window.
std::unordered_map<std::int64_t, int> SlidingWindowBa::placement_weights(std::size_t keyframes) const {
  std::unordered_map<std::int64_t, int> weight;
  for (std::size_t k = 0; k < std::min(keyframes, window_.size()); ++k)
    for (const BaObservation& o : window_[k].observations) weight[o.landmark_id] += std::isfinite(o.u_right) ? 2 : 1;
  if (prior_)
    for (std::int64_t id : prior_->landmark_ids) weight[id] += 2;
  return weight;
}

// The oldest keyframe's observations that go into its marginalization: of landmarks the last
// solve placed (over its `solved` keyframes: a landmark only a newer one places is still at its
// first estimate, no point to linearize at) and in front of the camera, that either leave with
// the keyframe, are in the prior already, or are among the max_prior_landmarks (prior included)
// shared ones with the most observations left in the window. Leaving the others out loses
// their information, never adds any, and bounds the prior.
std::vector<BaObservation> SlidingWindowBa::observations_to_marginalize(
    std::size_t solved, const std::unordered_map<std::int64_t, int>& seen_after) const {
  const Keyframe& old = window_.front();
  const std::unordered_map<std::int64_t, int> weight = placement_weights(solved);
  std::unordered_set<std::int64_t> in_prior;
  if (prior_) in_prior.insert(prior_->landmark_ids.begin(), prior_->landmark_ids.end());
  int budget = config_.max_prior_landmarks;
  for (std::int64_t id : in_prior) budget -= seen_after.count(id) ? 1 : 0;
  std::vector<BaObservation> usable;
  std::vector<std::pair<int, std::int64_t>> shared;  // (-observations left, id)
  for (const BaObservation& o : old.observations) {
    const auto w = weight.find(o.landmark_id);
    if (w == weight.end() || w->second < 2) continue;
    if ((old.q_cw * landmarks_.at(o.landmark_id) + old.t_cw).z() < config_.min_depth_m) continue;
    usable.push_back(o);
    const auto left = seen_after.find(o.landmark_id);
    if (left != seen_after.end() && !in_prior.count(o.landmark_id)) shared.emplace_back(-left->second, o.landmark_id);
  }
  std::sort(shared.begin(), shared.end());
  shared.erase(std::unique(shared.begin(), shared.end()), shared.end());
  std::unordered_set<std::int64_t> chosen;
  for (std::size_t i = 0; i < shared.size() && static_cast<int>(i) < budget; ++i) chosen.insert(shared[i].second);
  std::vector<BaObservation> out;
  for (const BaObservation& o : usable) {
    if (!seen_after.count(o.landmark_id) || in_prior.count(o.landmark_id) || chosen.count(o.landmark_id)) out.push_back(o);
  }
  return out;
}

// The oldest keyframe's pose (constant while no prior holds the gauge), the landmarks no other
// keyframe observes, its chosen observations and the previous prior, into a prior on the
// landmarks it shares with the rest of the window.
void SlidingWindowBa::marginalize_oldest(std::size_t solved) {
  Keyframe& old = window_.front();
  std::unordered_map<std::int64_t, int> seen_after;  // observations in the rest of the window
  for (auto kf = std::next(window_.begin()); kf != window_.end(); ++kf)
    for (const BaObservation& o : kf->observations) ++seen_after[o.landmark_id];
  const BlockRole pose_role = prior_ ? BlockRole::kMarginalize : BlockRole::kConstant;
  std::vector<LinearBlock> blocks{{old.q_cw.coeffs().data(), 4, std::make_shared<ceres::EigenQuaternionManifold>(), pose_role},
                                  {old.t_cw.data(), 3, nullptr, pose_role}};
  const ceres::HuberLoss loss(config_.huber_px);
  std::vector<std::unique_ptr<ceres::CostFunction>> costs;
  std::vector<LinearTerm> terms;
  std::vector<std::int64_t> ids;
  for (const BaObservation& o : observations_to_marginalize(solved, seen_after)) {
    costs.emplace_back(make_cost(camera_, o));
    terms.push_back({costs.back().get(), &loss, {old.q_cw.coeffs().data(), old.t_cw.data(), landmarks_.at(o.landmark_id).data()}});
    ids.push_back(o.landmark_id);
  }
  if (prior_) {
    LinearTerm t{prior_->cost.get(), nullptr, {}};
    for (std::int64_t id : prior_->landmark_ids) t.blocks.push_back(landmarks_.at(id).data());
    terms.push_back(std::move(t));
    ids.insert(ids.end(), prior_->landmark_ids.begin(), prior_->landmark_ids.end());
  }
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  std::unordered_map<const double*, std::int64_t> id_of;
  for (std::int64_t id : ids) {
    double* p = landmarks_.at(id).data();
    blocks.push_back({p, 3, nullptr, seen_after.count(id) ? BlockRole::kKeep : BlockRole::kMarginalize});
    id_of.emplace(p, id);
  }
  auto m = marginalize(terms, blocks);
  prior_.reset();  // after marginalize(): the old prior is one of its terms
  if (!m || m->rank < kMinPriorRank) return;  // fixed-lag until the next marginalization
  Prior prior{std::shared_ptr<const MarginalPrior>(std::move(m->prior)), {}};
  for (const double* p : m->blocks) prior.landmark_ids.push_back(id_of.at(p));
  prior_ = std::make_shared<const Prior>(std::move(prior));
}

void SlidingWindowBa::add_terms(ceres::Problem* problem, SolveTerms* w, BaSummary* out) {
  std::unordered_map<std::int64_t, int> weight = placement_weights(window_.size());
  ceres::LossFunction* loss = new ceres::HuberLoss(config_.huber_px);  // owned by the problem
  std::unordered_set<std::int64_t> added;
  for (Keyframe& kf : window_) {
    problem->AddParameterBlock(kf.q_cw.coeffs().data(), 4, new ceres::EigenQuaternionManifold);
    problem->AddParameterBlock(kf.t_cw.data(), 3);
    for (const BaObservation& o : kf.observations) {
      if (weight[o.landmark_id] < 2) continue;
      Eigen::Vector3d& p = landmarks_.at(o.landmark_id);
      if ((kf.q_cw * p + kf.t_cw).z() < config_.min_depth_m) continue;
      ceres::CostFunction* cost = make_cost(camera_, o);
      problem->AddResidualBlock(cost, loss, kf.q_cw.coeffs().data(), kf.t_cw.data(), p.data());
      w->terms.push_back({cost, loss, {kf.q_cw.coeffs().data(), kf.t_cw.data(), p.data()}});
      if (added.insert(o.landmark_id).second) w->landmark_ids.push_back(o.landmark_id);
      ++out->residual_blocks;
    }
  }
  if (prior_) {
    LinearTerm t{prior_->cost.get(), nullptr, {}};
    for (std::int64_t id : prior_->landmark_ids) {
      t.blocks.push_back(landmarks_.at(id).data());
      w->prior_ids.insert(id);
      if (added.insert(id).second) w->landmark_ids.push_back(id);
    }
    problem->AddResidualBlock(prior_->cost->clone().release(), nullptr, t.blocks);
    w->terms.push_back(std::move(t));
    ++out->residual_blocks;
  }
  out->landmarks = static_cast<int>(added.size());
  add_imu_terms(problem, w, out);
}

// Consecutive keyframes linked by a preintegration (see the header); costs owned by the problem.
void SlidingWindowBa::add_imu_terms(ceres::Problem* problem, SolveTerms* w, BaSummary* out) {
  const BaImuConfig& c = config_.imu;
  std::unordered_set<const double*> in_problem;
  const auto term = [&](std::unique_ptr<ceres::CostFunction> cost, std::vector<double*> blocks) {
    ceres::CostFunction* raw = cost.release();
    problem->AddResidualBlock(raw, nullptr, blocks);
    w->terms.push_back({raw, nullptr, std::move(blocks)});
    ++out->residual_blocks;
  };
  const auto motion = [&](Keyframe& kf) {
    if (in_problem.insert(kf.v_w.data()).second) w->motion_blocks.emplace_back(kf.v_w.data(), 3);
    if (in_problem.insert(kf.bias.data()).second) w->motion_blocks.emplace_back(kf.bias.data(), 6);
  };
  bool chained = false;
  for (std::size_t k = 1; k < window_.size(); ++k) {
    Keyframe &i = window_[k - 1], &j = window_[k];
    std::unique_ptr<ceres::CostFunction> imu;
    if (i.has_motion && j.imu_from_previous && j.imu_previous_id == i.id)
      imu = make_imu_cost(*j.imu_from_previous, c.extrinsics, c.gravity_world_mps2);
    if (!imu) {
      chained = false;
      continue;
    }
    motion(i);
    motion(j);
    if (!chained) term(make_bias_prior_cost(c.accel_bias_sigma_mps2, c.gyro_bias_sigma_radps), {i.bias.data()});
    term(std::move(imu), {i.q_cw.coeffs().data(), i.t_cw.data(), i.v_w.data(), i.bias.data(), j.q_cw.coeffs().data(),
                          j.t_cw.data(), j.v_w.data()});
    term(make_bias_walk_cost(j.imu_from_previous->dt_s(), c.accel_bias_walk_mps3_per_sqrt_hz, c.gyro_bias_walk_radps2_per_sqrt_hz),
         {i.bias.data(), j.bias.data()});
    ++out->imu_factors;
    chained = true;
  }
}

// Without a prior: DENSE_SCHUR, the oldest keyframe constant (the fixed-lag solve). With one:
// the prior couples its landmarks, so they cannot all be eliminated first; Ceres's own
// ordering (a maximal independent set of the Hessian's graph, in the order the blocks were
// added, so the same on every run: an explicit ParameterBlockOrdering orders each group by
// address) eliminates the other landmarks, and the reduced system (poses, the prior's dense
// landmarks) is solved by conjugate gradients (ITERATIVE_SCHUR, Schur-Jacobi): a dense
// Cholesky of it costs ~10x more per iteration with a few hundred prior landmarks.
void SlidingWindowBa::configure_solver(ceres::Problem* problem, ceres::Solver::Options* options) {
  options->linear_solver_type = ceres::DENSE_SCHUR;
  if (!prior_) {
    problem->SetParameterBlockConstant(window_.front().q_cw.coeffs().data());
    problem->SetParameterBlockConstant(window_.front().t_cw.data());
    return;
  }
  options->linear_solver_type = ceres::ITERATIVE_SCHUR;
  options->preconditioner_type = ceres::SCHUR_JACOBI;
}

BaSummary SlidingWindowBa::solve() {
  BaSummary out;
  out.keyframes = static_cast<int>(window_.size());
  if (window_.size() >= 2) solve_window(&out);
  if (config_.marginalize && static_cast<int>(window_.size()) > config_.window_keyframes) {
    if (out.usable) {
      marginalize_oldest(window_.size());
    } else {
      prior_.reset();  // nothing sound to linearize at: fixed-lag until the next marginalization
    }
    window_.pop_front();
    drop_unobserved_landmarks();
  }
  return out;
}

void SlidingWindowBa::solve_window(BaSummary* out) {
  ceres::Problem problem;
  SolveTerms w;
  add_terms(&problem, &w, out);
  if (out->residual_blocks == 0) return;
  ceres::Solver::Options options;
  configure_solver(&problem, &options);
  options.max_num_iterations = config_.max_iterations;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  for (Keyframe& kf : window_) kf.q_cw.normalize();
  out->iterations = static_cast<int>(summary.iterations.size());
  out->initial_cost = summary.initial_cost;
  out->final_cost = summary.final_cost;
  out->usable = summary.IsSolutionUsable();
  if (out->usable && config_.covariance) out->has_covariance = newest_pose_covariance(w, &out->newest_pose_covariance);
}

// The newest pose's block of the inverse of the window's information, landmarks outside the
// prior eliminated by their 3x3 blocks first; in the solve's gauge.
bool SlidingWindowBa::newest_pose_covariance(const SolveTerms& w, Eigen::Matrix<double, 6, 6>* covariance) {
  auto quaternion = std::make_shared<ceres::EigenQuaternionManifold>();
  std::vector<LinearBlock> blocks;
  for (std::size_t i = 0; i < window_.size(); ++i) {
    const BlockRole role = i == 0 && !prior_ ? BlockRole::kConstant : BlockRole::kKeep;
    blocks.push_back({window_[i].q_cw.coeffs().data(), 4, quaternion, role});
    blocks.push_back({window_[i].t_cw.data(), 3, nullptr, role});
  }
  for (std::int64_t id : w.landmark_ids) {
    blocks.push_back({landmarks_.at(id).data(), 3, nullptr, w.prior_ids.count(id) ? BlockRole::kKeep : BlockRole::kMarginalize});
  }
  // Velocities and biases couple keyframes, so they cannot be eliminated block by block like
  // the landmarks: kept, after the poses (the newest pose's index below stays).
  for (const auto& [values, size] : w.motion_blocks) blocks.push_back({values, size, nullptr, BlockRole::kKeep});
  const auto reduced = reduce(w.terms, blocks);
  if (!reduced) return false;
  const ReducedSystem& red = *reduced;
  // The newest pose's blocks are the last two pose blocks, kept after every other pose.
  const int newest_q = 2 * static_cast<int>(window_.size()) - 2;
  const auto at = std::find(red.blocks.begin(), red.blocks.end(), newest_q);
  if (at == red.blocks.end() || std::next(at) == red.blocks.end()) return false;
  const int oq = red.offset[at - red.blocks.begin()], ot = red.offset[at - red.blocks.begin() + 1];
  const Eigen::LLT<Eigen::MatrixXd> llt(red.H);
  if (llt.info() != Eigen::Success) return false;
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(red.H.rows(), 6);
  E.block<3, 3>(oq, 0).setIdentity();
  E.block<3, 3>(ot, 3).setIdentity();
  const Eigen::MatrixXd X = llt.solve(E);
  Eigen::Matrix<double, 6, 6> tangent;
  tangent << X.block<3, 6>(oq, 0), X.block<3, 6>(ot, 0);
  const Keyframe& newest = window_.back();
  const Eigen::Matrix<double, 6, 6> G = world_pose_jacobian(newest.q_cw, newest.t_cw);
  const Eigen::Matrix<double, 6, 6> c = G * tangent * G.transpose();
  *covariance = 0.5 * (c + c.transpose());
  return covariance->allFinite();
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

bool SlidingWindowBa::keyframe_imu_state(std::int64_t keyframe_id, KeyframeImuState* state) const {
  for (const Keyframe& kf : window_) {
    if (kf.id != keyframe_id || !kf.has_motion) continue;
    state->velocity_world_mps = kf.v_w;
    state->bias.accel_mps2 = kf.bias.head<3>();
    state->bias.gyro_radps = kf.bias.tail<3>();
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

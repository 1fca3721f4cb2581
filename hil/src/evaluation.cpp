// Closed-loop evaluation of one trajectory (see evaluation.hpp).
#include "apace/hil/evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <unordered_map>

#include "apace/core/stopwatch.hpp"
#include "apace/vio/pose_covariance.hpp"

namespace apace {
namespace {

std::uint64_t mix(std::uint64_t seed, std::uint64_t salt) {
  Rng r(seed ^ (salt * 0x9e3779b97f4a7c15ULL));
  return r.next_u64();
}

Eigen::Isometry3d body_pose(const VehicleState& s) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = s.R;
  t.translation() = s.p;
  return t;
}

// The body pose dt from the state's time at its constant velocity and body rates.
Eigen::Isometry3d body_pose_after(const VehicleState& s, double dt) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  const double w = s.omega.norm();
  const Eigen::Matrix3d dR = w > 0 ? Eigen::AngleAxisd(w * dt, s.omega / w).toRotationMatrix() : Eigen::Matrix3d::Identity();
  t.linear() = s.R * dR;
  t.translation() = s.p + dt * s.v;
  return t;
}

// The vehicle's substeps of one camera frame ending at t_end_s, each followed by an IMU sample
// to the VO when there is an IMU.
Status step_vehicle(QuadrotorSim& sim, const Trajectory& trajectory, int substeps, double dt, double t_end_s,
                    ImuSimulator* imu, bool fused, StereoVo& vo) {
  for (int k = 0; k < substeps; ++k) {
    const Eigen::Vector3d v_before = sim.state().v;
    sim.step(trajectory, dt);
    if (!imu) continue;
    const double t = t_end_s - (substeps - 1 - k) * dt;
    auto s = imu->sample(t, sim.state(), (sim.state().v - v_before) / dt);
    if (!s) return make_error(s.error().code, "evaluation: imu: " + s.error().message);
    auto added = fused ? vo.add_imu(t, s->accel_body_mps2, s->gyro_body_radps) : vo.add_gyro(t, s->gyro_body_radps);
    if (!added) return make_error(added.error().code, "evaluation: imu: " + added.error().message);
  }
  return {};
}

}  // namespace

// One estimated frame's position NEES against the body's published covariance.
void add_nees(const VoFrame& fr, const Eigen::Isometry3d& T_lb, const Eigen::Vector3d& error, RunResult* res) {
  if (!(fr.pose_covariance(0, 0) < StereoVo::kUnknownVariance)) return;  // the reset pose, not an estimate
  const Eigen::Matrix3d P = body_pose_covariance(fr.pose_covariance, fr.T_world_cam, T_lb).topLeftCorner<3, 3>();
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(P);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0)) return;
  const double nees = error.dot(ldlt.solve(error));
  constexpr double kChi2Dof3P99 = 11.345;
  ++res->nees_frames;
  res->nees_sum += nees;
  res->nees_within_99 += nees <= kChi2Dof3P99 ? 1 : 0;
}

Result<RunResult> run_closed_loop(const Scenario& scenario, const Trajectory& trajectory, const EvalConfig& config,
                                  std::uint64_t seed) {
  if (trajectory.position.empty() || trajectory.yaw.empty()) {
    return make_error(ErrorCode::kInvalidArgument, "evaluation: empty trajectory");
  }
  if (!(config.sim_dt_s > 0 && config.sim_dt_s <= 0.01) || !(config.settle_s >= 0) || !(scenario.camera.rate_hz > 0)) {
    return make_error(ErrorCode::kInvalidArgument, "evaluation: sim_dt_s in (0, 0.01], settle_s >= 0 and a camera rate > 0");
  }
  if (!(config.exposure_s >= 0 && config.exposure_s < 1.0 / scenario.camera.rate_hz)) {
    return make_error(ErrorCode::kInvalidArgument, "evaluation: exposure_s in [0, one camera frame)");
  }
  const PinholeCamera cam = PinholeCamera::from_spec(scenario.camera);
  auto renderer = Renderer::create(scenario, cam, config.render);
  if (!renderer) return make_error(renderer.error().code, renderer.error().message);
  StereoVoConfig vc = config.vo;
  vc.width_px = cam.width_px, vc.height_px = cam.height_px;
  vc.fx = cam.fx, vc.fy = cam.fy, vc.cx = cam.cx, vc.cy = cam.cy;
  vc.baseline_m = config.rig.baseline_m;
  vc.R_body_cam = config.rig.T_body_left().linear();
  vc.p_body_cam_m = config.rig.T_body_left().translation();
  vc.imu = config.imu == EvalConfig::Imu::kFused;
  auto vo = StereoVo::create(vc);
  if (!vo) return make_error(vo.error().code, vo.error().message);

  QuadrotorSim sim(config.vehicle, config.gains, mix(seed, 1));
  Rng image_noise(mix(seed, 2));
  sim.reset(trajectory);
  const int substeps = std::max(1, static_cast<int>(std::lround(1.0 / scenario.camera.rate_hz / config.sim_dt_s)));
  const double dt = 1.0 / scenario.camera.rate_hz / substeps;
  std::optional<ImuSimulator> imu;
  if (config.imu != EvalConfig::Imu::kOff) {
    ImuNoiseConfig ic = config.imu_noise;
    ic.rate_hz = 1.0 / dt;
    auto created = ImuSimulator::create(ic, mix(seed, 3));
    if (!created) return make_error(created.error().code, "evaluation: imu: " + created.error().message);
    imu.emplace(std::move(*created));
  }
  const Eigen::Isometry3d T_bl = config.rig.T_body_left();
  const Eigen::Isometry3d T_br = config.rig.T_body_right();
  const Eigen::Isometry3d T_lb = T_bl.inverse();
  if (auto s = vo->reset(body_pose(sim.state()) * T_bl); !s) return make_error(s.error().code, s.error().message);

  RunResult res;
  res.seed = seed;
  const double frame_dt = 1.0 / scenario.camera.rate_hz;
  const double t_end = trajectory.duration_s() + config.settle_s;
  const int frames = static_cast<int>(std::floor(t_end / frame_dt + 1e-9)) + 1;
  std::unordered_map<std::int64_t, Eigen::Vector3d> truth;  // track id -> true 3D point
  cv::Mat left, right, depth;
  double lost_run = 0.0;
  double sq = 0.0;
  bool initializing = true;
  int estimated = 0;
  std::vector<PoseSample> poses;
  for (int f = 0; f < frames; ++f) {
    if (f > 0) {
      Stopwatch sw;
      if (auto s = step_vehicle(sim, trajectory, substeps, dt, f * frame_dt, imu ? &*imu : nullptr,
                                config.imu == EvalConfig::Imu::kFused, *vo);
          !s) {
        return make_error(s.error().code, s.error().message);
      }
      res.sim_s += sw.elapsed_s();
    }
    const VehicleState& st = sim.state();
    if (!st.p.allFinite() || !st.R.allFinite()) return make_error(ErrorCode::kInfeasible, "evaluation: vehicle state diverged");
    const Eigen::Isometry3d T_wb = body_pose(st);
    const Eigen::Isometry3d T_wl = T_wb * T_bl;
    Stopwatch sw;
    Status ls, rs;
    if (config.exposure_s > 0) {
      const Eigen::Isometry3d T_open = body_pose_after(st, -0.5 * config.exposure_s);
      const Eigen::Isometry3d T_close = body_pose_after(st, 0.5 * config.exposure_s);
      ls = renderer->render_exposure(T_open * T_bl, T_close * T_bl, &image_noise, &left, &depth);
      if (ls) rs = renderer->render_exposure(T_open * T_br, T_close * T_br, &image_noise, &right, nullptr);
    } else {
      ls = renderer->render(T_wl, &image_noise, &left, &depth);
      if (ls) rs = renderer->render(T_wb * T_br, &image_noise, &right, nullptr);
    }
    if (!ls) {
      return make_error(ErrorCode::kInfeasible, "evaluation: t = " + std::to_string(f * frame_dt) + " s: " + ls.error().message);
    }
    if (!rs) return make_error(ErrorCode::kInfeasible, "evaluation: " + rs.error().message);
    res.render_s += sw.elapsed_s();
    sw.restart();
    // Until the VO has a map, its frame is anchored at the true pose of the frame that starts
    // it (the estimator starts at its first stereo pair with enough features).
    if (initializing && f > 0) {
      if (auto s = vo->reset(T_wl); !s) return make_error(s.error().code, s.error().message);
    }
    auto fr = vo->process(left, right, f * frame_dt);
    res.vo_s += sw.elapsed_s();
    if (!fr) return make_error(fr.error().code, fr.error().message);

    RunSample smp;
    smp.t_s = f * frame_dt;
    smp.p_true = st.p;
    smp.p_est = (fr->T_world_cam * T_lb).translation();
    smp.yaw_true_rad = std::atan2(st.R(1, 0), st.R(0, 0));
    smp.lost = fr->lost;
    smp.initializing = initializing = fr->initializing;
    smp.rejected_jump = fr->rejected_jump;
    res.rejected_jumps += fr->rejected_jump ? 1 : 0;
    res.relocalizations += fr->relocalized ? 1 : 0;
    res.back_end_rejections += fr->ba_rejected ? 1 : 0;
    res.vo_front_s += fr->front_end_s, res.vo_back_s += fr->back_end_s;
    res.vo_front_max_s = std::max(res.vo_front_max_s, fr->front_end_s);
    res.vo_back_max_s = std::max(res.vo_back_max_s, fr->back_end_s);
    if (!fr->initializing) poses.push_back({T_wb, fr->T_world_cam * T_lb});
    smp.tracked = fr->tracked;
    smp.matched = fr->matched;
    // Tracks against the renderer's depth: true points of new tracks, then the inliers' check.
    const Eigen::Isometry3d T_lw = T_wl.inverse();
    for (const VoTrack& t : fr->tracks) {
      if (t.created) {
        const int u = std::clamp(static_cast<int>(std::lround(t.uv.x())), 0, cam.width_px - 1);
        const int v = std::clamp(static_cast<int>(std::lround(t.uv.y())), 0, cam.height_px - 1);
        const double z = depth.at<float>(v, u);
        const Eigen::Vector3d pc((t.uv.x() - cam.cx) * z / cam.fx, (t.uv.y() - cam.cy) * z / cam.fy, z);
        truth[t.id] = T_wl * pc;
        continue;
      }
      if (!t.inlier) continue;
      const auto it = truth.find(t.id);
      if (it == truth.end()) continue;
      ++res.inliers;
      const Eigen::Vector3d pc = T_lw * it->second;
      bool wrong = pc.z() <= 0.0;
      if (!wrong) {
        const Eigen::Vector2d pred = cam.project(pc);
        wrong = (pred - t.uv.cast<double>()).norm() > config.wrong_track_px;
        const int u = static_cast<int>(std::lround(pred.x())), v = static_cast<int>(std::lround(pred.y()));
        if (!wrong && u >= 0 && v >= 0 && u < cam.width_px && v < cam.height_px) {
          wrong = depth.at<float>(v, u) < 0.95 * pc.z() - 0.05;  // occluded
        }
      }
      if (wrong) ++smp.wrong_inliers, ++res.wrong_inliers;
    }
    lost_run = smp.lost ? lost_run + frame_dt : 0.0;
    if (smp.lost) res.lost_s += frame_dt;
    res.max_lost_s = std::max(res.max_lost_s, lost_run);
    res.samples.push_back(smp);
    if (smp.initializing) {
      res.init_s += frame_dt;
      continue;
    }
    sq += (smp.p_est - smp.p_true).squaredNorm();
    ++estimated;
    add_nees(*fr, T_lb, smp.p_est - smp.p_true, &res);
  }
  if (estimated == 0) {
    res.fail = true, res.fail_reason = "never_initialized";
    res.rmse_m = res.goal_error_m = std::numeric_limits<double>::quiet_NaN();
    return res;
  }
  res.rmse_m = std::sqrt(sq / static_cast<double>(estimated));
  res.rpe_1m = relative_pose_error(poses, 1.0);
  res.rpe_5m = relative_pose_error(poses, 5.0);
  res.rpe_10m = relative_pose_error(poses, 10.0);
  res.goal_error_m = (res.samples.back().p_est - res.samples.back().p_true).norm();
  if (res.goal_error_m > config.fail_goal_error_m) {
    res.fail = true, res.fail_reason = "goal_error";
  } else if (res.max_lost_s > config.fail_lost_s + 1e-9) {
    res.fail = true, res.fail_reason = "lost";
  }
  return res;
}

RunStatistics summarize_runs(const std::vector<RunResult>& runs) {
  RunStatistics s;
  s.runs = static_cast<int>(runs.size());
  std::vector<double> ge, rmse, rpe1, rpe5, rpe10;
  long long inl = 0, wrong = 0, frames = 0, lost = 0, nees_frames = 0, nees_within = 0;
  double nees_sum = 0;
  double matched = 0;
  for (const RunResult& r : runs) {
    if (r.fail) {
      ++s.fail;
    } else {
      ge.push_back(r.goal_error_m);
      rmse.push_back(r.rmse_m);
      if (r.rpe_1m.segments > 0) rpe1.push_back(r.rpe_1m.mean_fraction);
      if (r.rpe_5m.segments > 0) rpe5.push_back(r.rpe_5m.mean_fraction);
      if (r.rpe_10m.segments > 0) rpe10.push_back(r.rpe_10m.mean_fraction);
    }
    inl += r.inliers, wrong += r.wrong_inliers;
    s.rejected_jumps += r.rejected_jumps;
    s.relocalizations += r.relocalizations;
    s.back_end_rejections += r.back_end_rejections;
    nees_frames += r.nees_frames, nees_within += r.nees_within_99, nees_sum += r.nees_sum;
    s.init_s += r.init_s / static_cast<double>(runs.size());
    s.vo_front_ms += 1e3 * r.vo_front_s, s.vo_back_ms += 1e3 * r.vo_back_s;
    s.vo_back_max_ms = std::max(s.vo_back_max_ms, 1e3 * r.vo_back_max_s);
    for (const RunSample& x : r.samples) matched += x.matched, lost += x.lost ? 1 : 0, ++frames;
  }
  const auto mean_std = [](const std::vector<double>& v, double* m, double* sd) {
    if (v.empty()) {
      *m = *sd = std::numeric_limits<double>::quiet_NaN();
      return;
    }
    double a = 0;
    for (double x : v) a += x;
    a /= static_cast<double>(v.size());
    double q = 0;
    for (double x : v) q += (x - a) * (x - a);
    *m = a;
    *sd = v.size() > 1 ? std::sqrt(q / static_cast<double>(v.size() - 1)) : 0.0;
  };
  mean_std(ge, &s.ge_avg_m, &s.ge_std_m);
  mean_std(rmse, &s.rmse_avg_m, &s.rmse_std_m);
  double unused = 0;
  mean_std(rpe1, &s.rpe_1m, &unused);
  mean_std(rpe5, &s.rpe_5m, &unused);
  mean_std(rpe10, &s.rpe_10m, &unused);
  if (frames > 0) s.vo_front_ms /= static_cast<double>(frames), s.vo_back_ms /= static_cast<double>(frames);
  s.wrong_inlier_share = inl > 0 ? static_cast<double>(wrong) / static_cast<double>(inl) : 0.0;
  s.mean_matched = frames > 0 ? matched / static_cast<double>(frames) : 0.0;
  s.lost_share = frames > 0 ? static_cast<double>(lost) / static_cast<double>(frames) : 0.0;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  s.nees_mean = nees_frames > 0 ? nees_sum / static_cast<double>(nees_frames) : nan;
  s.nees_99_share = nees_frames > 0 ? static_cast<double>(nees_within) / static_cast<double>(nees_frames) : nan;
  return s;
}

}  // namespace apace

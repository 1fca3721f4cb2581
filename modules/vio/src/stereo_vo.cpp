// Stereo visual odometry (see stereo_vo.hpp).
#include "apace/vio/stereo_vo.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <unordered_map>
#include <unordered_set>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "apace/core/stopwatch.hpp"

namespace apace {
namespace {

cv::Mat camera_matrix(const StereoVoConfig& c) {
  return (cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
}

bool inside(const cv::Point2f& p, int w, int h, float margin) {
  return p.x >= margin && p.y >= margin && p.x <= static_cast<float>(w) - 1 - margin &&
         p.y <= static_cast<float>(h) - 1 - margin;
}

// Pose T_world_cam <-> OpenCV's rvec/tvec (world -> camera).
void to_rvec_tvec(const Eigen::Isometry3d& T_wc, cv::Mat* rvec, cv::Mat* tvec) {
  const Eigen::Matrix3d R_cw = T_wc.linear().transpose();
  const Eigen::Vector3d t_cw = -R_cw * T_wc.translation();
  cv::Mat R(3, 3, CV_64F);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R.at<double>(i, j) = R_cw(i, j);
  cv::Rodrigues(R, *rvec);
  *tvec = (cv::Mat_<double>(3, 1) << t_cw.x(), t_cw.y(), t_cw.z());
}

Eigen::Isometry3d from_rvec_tvec(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Eigen::Matrix3d R_cw;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R_cw(i, j) = R.at<double>(i, j);
  const Eigen::Vector3d t_cw(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R_cw.transpose();
  T.translation() = -R_cw.transpose() * t_cw;
  return T;
}

}  // namespace

Status StereoVoConfig::validate() const {
  const auto bad = [](const std::string& what) { return make_error(ErrorCode::kInvalidArgument, "stereo_vo: " + what); };
  if (width_px < 32 || height_px < 32) return bad("image size must be at least 32 x 32");
  if (!(fx > 0) || !(fy > 0) || !std::isfinite(cx) || !std::isfinite(cy)) return bad("intrinsics must be positive/finite");
  if (!(baseline_m > 0) || !std::isfinite(baseline_m)) return bad("baseline_m must be > 0");
  if (max_features < 8 || min_distance_px < 1) return bad("max_features >= 8 and min_distance_px >= 1 required");
  if (!(min_eigenvalue > 0)) return bad("min_eigenvalue must be > 0");
  if (klt_window_px < 5 || klt_levels < 0 || klt_levels > 6) return bad("klt_window_px >= 5, klt_levels in [0, 6]");
  if (!(max_fb_error_px > 0) || !(max_stereo_dv_px > 0)) return bad("error bounds must be > 0");
  if (!(min_depth_m > 0) || !(max_depth_m > min_depth_m)) return bad("0 < min_depth_m < max_depth_m required");
  if (!(ransac_reprojection_px > 0) || ransac_iterations < 1) return bad("RANSAC parameters must be positive");
  if (min_inliers < 6) return bad("min_inliers must be >= 6");
  if (keyframe_min_matched < min_inliers) return bad("keyframe_min_matched must be >= min_inliers");
  if (!(max_step_m > 0)) return bad("max_step_m must be > 0");
  if (ba_keyframe_interval < 1) return bad("ba_keyframe_interval must be >= 1");
  if (!(relocalize_s >= 0) || !std::isfinite(relocalize_s)) return bad("relocalize_s must be >= 0");
  if (!(lost_position_sigma_mps >= 0) || !(lost_rotation_sigma_dps >= 0) || !std::isfinite(lost_position_sigma_mps) ||
      !std::isfinite(lost_rotation_sigma_dps)) {
    return bad("lost_position_sigma_mps and lost_rotation_sigma_dps must be >= 0");
  }
  if (auto s = ba.validate(); !s) return bad(s.error().message);
  if (imu && !bundle_adjustment) return bad("imu needs bundle_adjustment");
  if (!p_body_cam_m.allFinite()) return bad("p_body_cam_m must be finite");
  if (!R_body_cam.allFinite() || !(R_body_cam.transpose() * R_body_cam).isIdentity(1e-6) || !(R_body_cam.determinant() > 0))
    return bad("R_body_cam must be a rotation");
  if (!(prior.max_predict_s >= 0) || !(prior.gate_m > 0) || !(prior.gate_deg > 0) || !(prior.gate_growth_mps >= 0) ||
      !(prior.gate_growth_dps >= 0)) {
    return bad("prior: max_predict_s, gate_growth_* >= 0 and gate_m, gate_deg > 0 required");
  }
  return {};
}

Result<StereoVo> StereoVo::create(const StereoVoConfig& config) {
  if (auto s = config.validate(); !s) return make_error(s.error().code, s.error().message);
  StereoVo vo;
  vo.config_ = config;
  vo.prior_ = MotionPrior(config.prior);
  if (config.bundle_adjustment) {
    BaConfig bc = config.ba;
    bc.imu.extrinsics = {config.R_body_cam, config.p_body_cam_m};
    vo.config_.ba = bc;
    auto ba = SlidingWindowBa::create(bc, {config.fx, config.fy, config.cx, config.cy, config.baseline_m});
    if (!ba) return make_error(ba.error().code, "stereo_vo: " + ba.error().message);
    if (config.ba_threaded) {
      vo.async_ = std::make_unique<AsyncBackEnd>(std::move(*ba));
    } else {
      vo.ba_.emplace(std::move(*ba));
    }
  }
  return vo;
}

Status StereoVo::reset(const Eigen::Isometry3d& T_world_cam) {
  if (!T_world_cam.matrix().allFinite()) return make_error(ErrorCode::kInvalidArgument, "stereo_vo: non-finite start pose");
  pose_ = T_world_cam;
  has_pose_ = true;
  first_ = true;
  points_.clear();
  prev_pyramid_.clear();
  clear_back_end();
  snapshot_.reset();
  last_good_ = {};
  frame_index_ = last_keyframe_ = 0;
  has_last_t_ = false;
  return {};
}

// Stereo: left -> right, then right -> left from the forward results; the right image's column
// of each left pixel, NaN where the match fails a check (forward-backward, same row, depth range).
std::vector<float> StereoVo::right_columns(const cv::Mat& left, const cv::Mat& right, const std::vector<cv::Point2f>& pl) const {
  const StereoVoConfig& c = config_;
  std::vector<float> out(pl.size(), std::numeric_limits<float>::quiet_NaN());
  if (pl.empty()) return out;
  const cv::Size win(c.klt_window_px, c.klt_window_px);
  const cv::TermCriteria term(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
  std::vector<cv::Point2f> pr, pb;
  std::vector<unsigned char> st1, st2;
  std::vector<float> err;
  cv::calcOpticalFlowPyrLK(left, right, pl, pr, st1, err, win, c.klt_levels, term);
  cv::calcOpticalFlowPyrLK(right, left, pr, pb, st2, err, win, c.klt_levels, term);
  for (std::size_t i = 0; i < pl.size(); ++i) {
    if (!st1[i] || !st2[i]) continue;
    if (cv::norm(pb[i] - pl[i]) > c.max_fb_error_px) continue;
    if (std::abs(pr[i].y - pl[i].y) > c.max_stereo_dv_px) continue;
    const double disparity = static_cast<double>(pl[i].x - pr[i].x);
    if (!(disparity > 0)) continue;
    const double z = c.fx * c.baseline_m / disparity;
    if (z < c.min_depth_m || z > c.max_depth_m) continue;
    out[i] = pr[i].x;
  }
  return out;
}

// Detects corners away from live tracks and triangulates them with the right image at the
// current pose; returns how many map points were added.
int StereoVo::add_points(const cv::Mat& left, const cv::Mat& right, int max_new) {
  if (max_new <= 0) return 0;
  const StereoVoConfig& c = config_;
  cv::Mat eig;
  cv::cornerMinEigenVal(left, eig, 5, 3);
  cv::Mat dil;
  cv::dilate(eig, dil, cv::Mat());
  const int border = c.klt_window_px / 2 + 1;
  // Occupancy grid of min_distance cells: live tracks block their cell and the neighbours.
  const int cell = c.min_distance_px;
  const int gw = c.width_px / cell + 1, gh = c.height_px / cell + 1;
  std::vector<unsigned char> occ(static_cast<std::size_t>(gw * gh), 0);
  const auto mark = [&](float x, float y) {
    const int gx = static_cast<int>(x) / cell, gy = static_cast<int>(y) / cell;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int X = gx + dx, Y = gy + dy;
        if (X >= 0 && Y >= 0 && X < gw && Y < gh) occ[static_cast<std::size_t>(Y * gw + X)] = 1;
      }
  };
  for (const MapPoint& p : points_) mark(p.uv.x, p.uv.y);
  struct Cand {
    float v;
    int x, y;
  };
  std::vector<Cand> cands;
  const float thr = static_cast<float>(c.min_eigenvalue);
  for (int y = border; y < c.height_px - border; ++y) {
    const float* e = eig.ptr<float>(y);
    const float* d = dil.ptr<float>(y);
    for (int x = border; x < c.width_px - border; ++x) {
      if (e[x] >= thr && e[x] >= d[x]) cands.push_back({e[x], x, y});
    }
  }
  std::sort(cands.begin(), cands.end(), [](const Cand& a, const Cand& b) {
    return a.v != b.v ? a.v > b.v : (a.y != b.y ? a.y < b.y : a.x < b.x);
  });
  std::vector<cv::Point2f> pl;
  for (const Cand& cd : cands) {
    if (static_cast<int>(pl.size()) >= 2 * max_new) break;  // some fail stereo
    const std::size_t k = static_cast<std::size_t>((cd.y / cell) * gw + cd.x / cell);
    if (occ[k]) continue;
    pl.emplace_back(static_cast<float>(cd.x), static_cast<float>(cd.y));
    mark(static_cast<float>(cd.x), static_cast<float>(cd.y));
  }
  if (pl.empty()) return 0;
  const std::vector<float> ur = right_columns(left, right, pl);
  const Eigen::Isometry3d T = pose_;
  int added = 0;
  for (std::size_t i = 0; i < pl.size() && added < max_new; ++i) {
    if (!std::isfinite(ur[i])) continue;
    const double z = c.fx * c.baseline_m / static_cast<double>(pl[i].x - ur[i]);
    const Eigen::Vector3d pc((pl[i].x - c.cx) * z / c.fx, (pl[i].y - c.cy) * z / c.fy, z);
    const Eigen::Vector3d pw = T * pc;
    const auto sigma = static_cast<float>(z * z * kDisparitySigmaPx / (c.fx * c.baseline_m));
    points_.push_back({next_id_++, pl[i], cv::Point3f(static_cast<float>(pw.x()), static_cast<float>(pw.y()),
                                                      static_cast<float>(pw.z())), true, ur[i], sigma});
    ++added;
  }
  return added;
}

// Tracks the map points previous -> current (starting where the prediction projects them, or
// at their previous pixel), then current -> previous from the forward results; keeps the
// points that pass the forward-backward check.
std::vector<StereoVo::MapPoint> StereoVo::track(const std::vector<MapPoint>& points, const std::vector<cv::Mat>& from,
                                                const std::vector<cv::Mat>& to, const Eigen::Isometry3d& predicted,
                                                BackwardStart backward) const {
  const StereoVoConfig& c = config_;
  if (points.empty()) return {};
  const cv::Size win(c.klt_window_px, c.klt_window_px);
  const cv::TermCriteria term(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
  std::vector<cv::Point2f> p0, p1, pb, guesses;
  const Eigen::Isometry3d T_cw = predicted.inverse();
  for (const MapPoint& p : points) {
    p0.push_back(p.uv);
    cv::Point2f guess = p.uv;
    if (c.motion_prior) {
      const Eigen::Vector3d pc = T_cw * Eigen::Vector3d(p.world.x, p.world.y, p.world.z);
      if (pc.z() > c.min_depth_m) {
        const cv::Point2f q(static_cast<float>(c.fx * pc.x() / pc.z() + c.cx), static_cast<float>(c.fy * pc.y() / pc.z() + c.cy));
        if (inside(q, c.width_px, c.height_px, 0.0f)) guess = q;
      }
    }
    p1.push_back(guess);
  }
  std::vector<unsigned char> st1, st2;
  std::vector<float> err;
  if (backward == BackwardStart::kMirroredPrediction) guesses = p1;
  cv::calcOpticalFlowPyrLK(from, to, p0, p1, st1, err, win, c.klt_levels, term, cv::OPTFLOW_USE_INITIAL_FLOW);
  if (backward == BackwardStart::kMirroredPrediction) {
    pb.resize(p0.size());
    for (std::size_t i = 0; i < p0.size(); ++i) pb[i] = p0[i] + (p1[i] - guesses[i]);
    cv::calcOpticalFlowPyrLK(to, from, p1, pb, st2, err, win, c.klt_levels, term, cv::OPTFLOW_USE_INITIAL_FLOW);
  } else {
    cv::calcOpticalFlowPyrLK(to, from, p1, pb, st2, err, win, c.klt_levels, term);
  }
  std::vector<MapPoint> kept;
  for (std::size_t i = 0; i < p0.size(); ++i) {
    if (!st1[i] || !st2[i] || !inside(p1[i], c.width_px, c.height_px, 2.0f)) continue;
    if (cv::norm(pb[i] - p0[i]) > c.max_fb_error_px) continue;
    MapPoint m = points[i];
    m.uv = p1[i];
    ++m.seen;
    kept.push_back(m);
  }
  return kept;
}

// PnP RANSAC selects the inliers; Levenberg-Marquardt on them from `start` gives the pose. A
// map on one plane (a wall) has two PnP solutions that explain the pixels about equally, and
// RANSAC's minimal fits sometimes return the far one; LM from the start stays in its basin.
bool StereoVo::measure(const std::vector<MapPoint>& points, const Eigen::Isometry3d& start, Eigen::Isometry3d* T,
                       std::vector<int>* inliers, std::optional<PoseCovariance>* covariance) const {
  const StereoVoConfig& c = config_;
  if (static_cast<int>(points.size()) < c.min_inliers) return false;
  std::vector<cv::Point3f> obj;
  std::vector<cv::Point2f> img;
  for (const MapPoint& p : points) obj.push_back(p.world), img.push_back(p.uv);
  cv::Mat rvec, tvec;
  to_rvec_tvec(start, &rvec, &tvec);
  const cv::Mat K = camera_matrix(c);
  try {
    const bool ok = cv::solvePnPRansac(obj, img, K, cv::noArray(), rvec, tvec, false, c.ransac_iterations,
                                       static_cast<float>(c.ransac_reprojection_px), 0.99, *inliers, cv::SOLVEPNP_AP3P);
    if (!ok || static_cast<int>(inliers->size()) < c.min_inliers) return false;
    std::vector<cv::Point3f> oi;
    std::vector<cv::Point2f> ii;
    for (int k : *inliers) oi.push_back(obj[static_cast<std::size_t>(k)]), ii.push_back(img[static_cast<std::size_t>(k)]);
    to_rvec_tvec(start, &rvec, &tvec);
    cv::solvePnPRefineLM(oi, ii, K, cv::noArray(), rvec, tvec);
    if (!cv::checkRange(rvec) || !cv::checkRange(tvec)) return false;
    if (covariance) *covariance = pnp_pose_covariance(oi, ii, K, rvec, tvec, kMinPixelSigmaPx);
  } catch (const cv::Exception&) {
    return false;  // degenerate geometry: a failed measurement
  }
  *T = from_rvec_tvec(rvec, tvec);
  return true;
}

// This frame as a keyframe job: its tracks' pixels, their right-image columns (stereo KLT
// again for the tracked ones) and their map points as first estimates.
BackEndJob StereoVo::make_job(const cv::Mat& left, const cv::Mat& right, double t_s) const {
  std::vector<cv::Point2f> tracked;
  for (const MapPoint& p : points_) tracked.push_back(p.uv);
  const std::vector<float> ur = right_columns(left, right, tracked);
  BackEndJob job;
  job.keyframe_id = frame_index_;
  job.T_world_cam = pose_;
  job.epoch = epoch_;
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const MapPoint& p = points_[i];
    BaObservation o;
    o.landmark_id = p.id;
    o.uv_left = Eigen::Vector2d(p.uv.x, p.uv.y);
    o.u_right = p.created ? static_cast<double>(p.u_right) : static_cast<double>(ur[i]);
    job.observations.push_back(o);
    job.initial_landmarks.emplace(p.id, Eigen::Vector3d(p.world.x, p.world.y, p.world.z));
  }
  if (config_.imu) {
    KeyframeImu motion;
    // The camera centre's velocity stands in for the body's (a first estimate: the lever arm's
    // share is small at flight rates).
    if (prior_.has_velocity()) motion.velocity_world_mps = prior_.velocity_world();
    if (last_posted_.id >= 0 && last_posted_.epoch == epoch_) {
      motion.previous_keyframe_id = last_posted_.id;
      motion.from_previous = imu_.preintegrate(last_posted_.t_s, t_s, config_.ba.imu.noise, imu_bias_);
    }
    job.imu = std::move(motion);
  }
  return job;
}

Status StereoVo::add_imu(double t_s, const Eigen::Vector3d& accel_body_mps2, const Eigen::Vector3d& rate_body_radps) {
  if (config_.imu) {
    if (auto s = imu_.add(t_s, accel_body_mps2, rate_body_radps); !s) return s;
  } else if (!accel_body_mps2.allFinite()) {
    return make_error(ErrorCode::kInvalidArgument, "imu: non-finite sample");
  }
  return gyro_.add(t_s, rate_body_radps);
}

// The keyframe at t_s went to the back end: the next one's preintegration starts there.
void StereoVo::keep_imu_since(double t_s) {
  last_posted_ = {frame_index_, t_s, epoch_};
  imu_.discard_before(t_s);
}

// A result that moves the keyframe by more than the prior's frame gate (its camera centre,
// and its rotation) is not applied (a window gone wrong must not teleport the estimate); the
// window is emptied and the frame says so. Otherwise the
// current pose and the prior follow the keyframe's correction, the live map points move to
// their refined positions and the others with the correction; with `cull` (the keyframe is
// this frame), tracks the window does not explain are dropped.
bool StereoVo::apply(const BackEndResult& r, bool cull, VoFrame* out) {
  if (!r.usable || r.epoch != epoch_) return false;
  if (!prior_.within_frame_gate(r.T_before, r.T_after)) {
    out->ba_rejected = true;
    clear_back_end();
    return false;
  }
  const Eigen::Isometry3d delta = r.T_after * r.T_before.inverse();
  pose_ = r.keyframe_id == frame_index_ ? r.T_after : delta * pose_;
  prior_.correct(delta);
  if (r.has_imu_state) imu_bias_ = r.imu_state.bias;
  // The window's landmarks now: refined positions; the ones it dropped are not published again.
  std::unordered_map<std::int64_t, VoLandmark> in_window;
  for (const auto& [id, x] : r.landmarks) {
    const auto it = window_landmarks_.find(id);
    if (it == window_landmarks_.end()) continue;
    it->second.position_world = x;
    in_window.insert(*it);
  }
  window_landmarks_ = std::move(in_window);
  if (r.summary.has_covariance) anchor_cov_ = gauge_covariance(r.keyframe_id) + r.summary.newest_pose_covariance;
  std::unordered_map<std::int64_t, Eigen::Vector3d> refined(r.landmarks.begin(), r.landmarks.end());
  move_views(delta, refined);
  const Eigen::Isometry3d T_cw = pose_.inverse();
  std::vector<MapPoint> kept;
  for (MapPoint& p : points_) {
    follow_correction(delta, refined, &p);
    const Eigen::Vector3d pc = T_cw * Eigen::Vector3d(p.world.x, p.world.y, p.world.z);
    const double du = config_.fx * pc.x() / pc.z() + config_.cx - p.uv.x, dv = config_.fy * pc.y() / pc.z() + config_.cy - p.uv.y;
    const double limit = config_.ransac_reprojection_px;
    if (!cull || (pc.z() > 0 && du * du + dv * dv <= limit * limit)) kept.push_back(p);
  }
  points_ = std::move(kept);
  return true;
}

// A point follows a back-end result: its refined position, or, not refined (triangulated from
// a pose of the uncorrected map; threaded: at a frame after the keyframe was posted), moved
// with that pose's correction.
void StereoVo::follow_correction(const Eigen::Isometry3d& delta, const std::unordered_map<std::int64_t, Eigen::Vector3d>& refined,
                                 MapPoint* p) {
  const auto it = refined.find(p->id);
  const Eigen::Vector3d x = it != refined.end() ? it->second : delta * Eigen::Vector3d(p->world.x, p->world.y, p->world.z);
  p->world = cv::Point3f(static_cast<float>(x.x()), static_cast<float>(x.y()), static_cast<float>(x.z()));
}

// The window keyframes' points follow a result as the live ones do.
void StereoVo::move_views(const Eigen::Isometry3d& delta, const std::unordered_map<std::int64_t, Eigen::Vector3d>& refined) {
  for (KeyframeView& v : views_)
    for (MapPoint& p : v.points) follow_correction(delta, refined, &p);
}

// The gyroscope's rotation since the last frame, in the camera frame, for the prediction.
bool StereoVo::predict_rotation(double t_s) {
  const std::optional<Eigen::Matrix3d> dR_body = gyro_.rotation(last_t_, t_s);
  gyro_.discard_before(t_s);
  if (!dR_body) return false;
  const Eigen::Matrix3d& R_bc = config_.R_body_cam;
  prior_.measured_rotation(t_s, R_bc.transpose() * *dR_body * R_bc);
  return true;
}

// The inliers' reprojection errors at the measured pose go into their RMS.
void StereoVo::score_inliers(const Eigen::Isometry3d& T) {
  const Eigen::Isometry3d T_cw = T.inverse();
  for (MapPoint& p : points_) {
    const Eigen::Vector3d pc = T_cw * Eigen::Vector3d(p.world.x, p.world.y, p.world.z);
    if (!(pc.z() > 0)) continue;
    const double du = config_.fx * pc.x() / pc.z() + config_.cx - p.uv.x, dv = config_.fy * pc.y() / pc.z() + config_.cy - p.uv.y;
    p.sq_error_px2 += static_cast<float>(du * du + dv * dv);
    ++p.measured;
  }
}

void StereoVo::fill_covariance(double t_s, VoFrame* out) {
  if (out->initializing || frame_index_ == init_frame_) {  // the map's first frame is the reset pose, not an estimate
    out->pose_covariance = PoseCovariance::Identity() * kUnknownVariance;
    return;
  }
  if (!out->lost && measurement_cov_) {
    out->has_measurement_covariance = true;
    out->measurement_covariance = *measurement_cov_;
    out->pose_covariance = anchor_cov_ + *measurement_cov_;
    last_measured_cov_ = out->pose_covariance;
    last_measured_t_ = t_s;
    return;
  }
  // Lost, or measured by a degenerate geometry: a prediction from the last measured covariance.
  constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
  out->pose_covariance = grown_pose_covariance(last_measured_cov_, t_s - last_measured_t_, config_.lost_position_sigma_mps,
                                               config_.lost_rotation_sigma_dps * kDegToRad);
}

void StereoVo::fill_landmarks(VoFrame* out) {
  out->landmarks.reserve(points_.size());
  std::unordered_set<std::int64_t> live;
  const bool back_end = ba_ || async_;
  for (const MapPoint& p : points_) {
    VoLandmark l;
    l.id = p.id;
    l.position_world = Eigen::Vector3d(p.world.x, p.world.y, p.world.z);
    l.depth_sigma_m = p.depth_sigma_m;
    l.reprojection_px = p.measured > 0 ? std::sqrt(static_cast<double>(p.sq_error_px2) / p.measured) : 0.0;
    l.observations = p.seen;
    out->landmarks.push_back(l);
    live.insert(p.id);
    if (back_end) window_landmarks_[p.id] = l;
  }
  std::vector<const VoLandmark*> held;
  for (const auto& [id, l] : window_landmarks_)
    if (!live.count(id)) held.push_back(&l);
  std::sort(held.begin(), held.end(), [](const VoLandmark* a, const VoLandmark* b) { return a->id < b->id; });
  for (const VoLandmark* l : held) out->landmarks.push_back(*l);
}

// The published covariance of the keyframe that held the gauge of keyframe_id's solve: the
// epoch's first keyframe with marginalization (the prior carries it), else the oldest of the
// window_keyframes posted up to keyframe_id (the constant one).
PoseCovariance StereoVo::gauge_covariance(std::int64_t keyframe_id) const {
  if (posted_.empty()) return PoseCovariance::Zero();
  if (config_.ba.marginalize) return epoch_first_cov_;
  std::size_t newest = posted_.size() - 1;
  while (newest > 0 && posted_[newest].first > keyframe_id) --newest;
  const std::size_t span = static_cast<std::size_t>(config_.ba.window_keyframes) - 1;
  return posted_[newest >= span ? newest - span : 0].second;
}

void StereoVo::clear_back_end() {
  ++epoch_;
  window_landmarks_.clear();
  views_.clear();
  posted_.clear();
  if (ba_) ba_->clear();
  if (async_) async_->clear();
}

// After the frame's output: inline, the keyframe is solved and applied now (seen from the next
// frame on); threaded, it is posted, and process() applies the result when it is ready.
void StereoVo::run_back_end(const cv::Mat& left, const cv::Mat& right, const std::vector<cv::Mat>& pyramid, VoFrame* out) {
  const Stopwatch back;
  last_keyframe_ = frame_index_;
  BackEndJob job = make_job(left, right, out->t_s);
  const auto remember = [&] {  // the keyframe entered the window: its gauge covariance may be asked for
    const PoseCovariance P = frame_index_ == init_frame_ ? PoseCovariance::Zero() : out->pose_covariance;  // the map's origin
    if (posted_.empty()) epoch_first_cov_ = P;
    posted_.emplace_back(frame_index_, P);
    keep_imu_since(out->t_s);
    while (posted_.size() > 2 * static_cast<std::size_t>(config_.ba.window_keyframes)) posted_.pop_front();
    views_.push_back(KeyframeView{pyramid, points_});
    while (views_.size() > static_cast<std::size_t>(config_.ba.window_keyframes)) views_.pop_front();
  };
  if (async_) {
    out->ba_posted = async_->post(std::move(job));
    if (out->ba_posted) remember();
  } else {
    remember();
    const BackEndResult r = run_back_end_job(*ba_, job);
    const std::size_t before = points_.size();
    out->ba = r.summary;
    out->ba_applied = apply(r, true, out);
    out->ba.culled = static_cast<int>(before - points_.size());
  }
  out->back_end_s = back.elapsed_s();
}

// The map from before the loss, tracked into this frame (KLT starting where the prediction
// projects each point, the backward check mirroring that start): the last measured frame's
// points from its image, then the window's landmarks it did not hold, each from the newest
// window keyframe that observed it; at most max_features, in that order.
std::vector<StereoVo::MapPoint> StereoVo::relocalization_points(const std::vector<cv::Mat>& pyramid,
                                                                const Eigen::Isometry3d& predicted) const {
  const Snapshot& s = *snapshot_;
  std::vector<MapPoint> found = track(s.points, s.pyramid, pyramid, predicted, BackwardStart::kMirroredPrediction);
  std::unordered_set<std::int64_t> taken;
  for (const MapPoint& p : s.points) taken.insert(p.id);
  for (auto v = s.window.rbegin(); config_.relocalize_window && v != s.window.rend(); ++v) {
    std::vector<MapPoint> unseen;
    for (const MapPoint& p : v->points)
      if (taken.insert(p.id).second) unseen.push_back(p);
    const std::vector<MapPoint> tracked = track(unseen, v->pyramid, pyramid, predicted, BackwardStart::kMirroredPrediction);
    found.insert(found.end(), tracked.begin(), tracked.end());
  }
  if (found.size() > static_cast<std::size_t>(config_.max_features)) found.resize(static_cast<std::size_t>(config_.max_features));
  for (MapPoint& p : found) p.created = false;
  return found;
}

// While recovering from a loss: the map from before it (relocalization_points), measured. A
// pose consistent with the prediction since that measurement replaces this frame's tracks
// (the map rebuilt while lost is dropped, and with it the error the prediction put into it).
// The snapshot expires relocalize_s after its frame.
bool StereoVo::relocalize(const std::vector<cv::Mat>& pyramid, const Eigen::Isometry3d& predicted, double t_s,
                          Eigen::Isometry3d* T, std::vector<int>* inliers) {
  if (t_s - snapshot_->t_s > config_.relocalize_s) {
    snapshot_.reset();
    return false;
  }
  std::vector<MapPoint> old = relocalization_points(pyramid, predicted);
  Eigen::Isometry3d Tr;
  std::vector<int> in;
  std::optional<PoseCovariance> cov;
  if (!measure(old, predicted, &Tr, &in, &cov) || !prior_.consistent_since_measured(Tr, t_s)) return false;
  *T = Tr;
  *inliers = std::move(in);
  points_ = std::move(old);
  measurement_cov_ = cov;
  anchor_cov_ = snapshot_->anchor;
  ++reset_counter_;
  snapshot_.reset();
  clear_back_end();
  return true;
}

Result<VoFrame> StereoVo::process(const cv::Mat& left, const cv::Mat& right, double t_s) {
  const StereoVoConfig& c = config_;
  if (!has_pose_) return make_error(ErrorCode::kNotConfigured, "stereo_vo: process before reset");
  if (left.empty() || right.empty()) return make_error(ErrorCode::kInvalidArgument, "stereo_vo: empty image");
  if (left.type() != CV_8UC1 || right.type() != CV_8UC1) {
    return make_error(ErrorCode::kInvalidArgument, "stereo_vo: images must be 8-bit grayscale");
  }
  if (left.cols != c.width_px || left.rows != c.height_px || right.size() != left.size()) {
    return make_error(ErrorCode::kInvalidArgument, "stereo_vo: image size differs from the configured " +
                                                       std::to_string(c.width_px) + "x" + std::to_string(c.height_px));
  }
  if (!std::isfinite(t_s) || (has_last_t_ && t_s <= last_t_)) {
    return make_error(ErrorCode::kInvalidArgument, "stereo_vo: time must be finite and strictly increasing");
  }
  const Stopwatch front;
  VoFrame out;
  out.t_s = t_s;
  for (MapPoint& p : points_) p.created = false;
  ++frame_index_;
  measurement_cov_.reset();
  if (async_) {
    if (std::optional<BackEndResult> r = async_->take()) {
      out.ba = r->summary;
      out.ba_applied = apply(*r, false, &out);
    }
  }
  std::vector<cv::Mat> pyramid;
  cv::buildOpticalFlowPyramid(left, pyramid, cv::Size(c.klt_window_px, c.klt_window_px), c.klt_levels);

  if (first_) {
    // Initializing: the first stereo pair with min_inliers triangulated points starts the map.
    prior_.reset(pose_, t_s);
    points_.clear();
    out.triangulated = add_points(left, right, c.max_features);
    first_ = out.triangulated < c.min_inliers;
    out.initializing = first_;
    out.keyframe = !first_;
    if (first_) points_.clear(), out.triangulated = 0;
    if (!first_) {
      ++reset_counter_;
      init_frame_ = frame_index_;
      anchor_cov_ = last_measured_cov_ = PoseCovariance::Zero();
      last_measured_t_ = t_s;
    }
  } else {
    if (c.motion_prior) out.gyro_predicted = predict_rotation(t_s);
    const Eigen::Isometry3d predicted = c.motion_prior ? prior_.predict(t_s) : pose_;
    points_ = track(points_, prev_pyramid_, pyramid, predicted);
    out.tracked = static_cast<int>(points_.size());
    Eigen::Isometry3d T;
    std::vector<int> inliers;
    bool measured = measure(points_, predicted, &T, &inliers, &measurement_cov_) &&
                    (T.translation() - pose_.translation()).norm() <= c.max_step_m;
    if (measured && c.motion_prior && !prior_.consistent(T, t_s)) {
      measured = false;
      out.rejected_jump = true;
    }
    if (snapshot_ && relocalize(pyramid, predicted, t_s, &T, &inliers)) {
      measured = true;
      out.rejected_jump = false;
      out.relocalized = true;
    }
    if (measured) {
      // Relocalized: the prior's anchor chain lives in the rebuilt map; move it by the same
      // correction, so the velocity is not the correction divided by a frame.
      if (out.relocalized) prior_.correct(T * predicted.inverse());
      pose_ = T;
      prior_.measured(T, t_s);
      std::vector<MapPoint> in;
      for (int k : inliers) in.push_back(points_[static_cast<std::size_t>(k)]);
      points_ = std::move(in);
      score_inliers(T);
      out.matched = static_cast<int>(points_.size());
      if (out.matched < c.keyframe_min_matched) {
        out.triangulated = add_points(left, right, c.max_features - out.matched);
        out.keyframe = out.triangulated > 0;
      }
    } else {
      // Lost: take the prediction, drop the tracks, rebuild the map here at that pose; the
      // last measured frame's map and the window's keyframe views are kept to relocalize
      // against (relocalize_s).
      out.lost = true;
      if (!snapshot_ && c.motion_prior && c.relocalize_s > 0 && last_good_.t_s >= 0) {
        snapshot_ = last_good_;
        snapshot_->window = views_;
      }
      pose_ = predicted;
      prior_.anchored(predicted, t_s);
      points_.clear();
      out.triangulated = add_points(left, right, c.max_features);
      out.keyframe = out.triangulated > 0;
    }
    if (!out.lost && !snapshot_) last_good_ = {points_, pyramid, t_s, anchor_cov_, {}};
  }
  fill_covariance(t_s, &out);
  if (out.triangulated > 0 && frame_index_ != init_frame_) anchor_cov_ = out.pose_covariance;  // new points inherit its uncertainty

  out.T_world_cam = pose_;
  for (const MapPoint& p : points_) {
    VoTrack t;
    t.id = p.id;
    t.uv = Eigen::Vector2f(p.uv.x, p.uv.y);
    t.point_world = Eigen::Vector3f(p.world.x, p.world.y, p.world.z);
    t.created = p.created;
    t.inlier = !p.created && !out.lost;
    out.tracks.push_back(t);
  }
  out.front_end_s = front.elapsed_s();
  const bool back_end = ba_ || async_;
  if (back_end && (out.lost || out.initializing)) {
    clear_back_end();
  } else if (back_end && (out.keyframe || frame_index_ - last_keyframe_ >= c.ba_keyframe_interval)) {
    run_back_end(left, right, pyramid, &out);
  }
  out.reset_counter = reset_counter_;
  out.landmarks_updated = out.keyframe || out.back_end_s > 0;
  if (out.landmarks_updated) fill_landmarks(&out);
  prev_pyramid_ = std::move(pyramid);
  last_t_ = t_s;
  has_last_t_ = true;
  return out;
}

}  // namespace apace

// Stereo visual odometry (see stereo_vo.hpp).
#include "apace/vio/stereo_vo.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <opencv2/video/tracking.hpp>

#include "apace/core/stopwatch.hpp"

namespace apace {
namespace {

constexpr int kProjectPointsJacobianCols = 15;  // OpenCV 4: rvec 3, tvec 3, f 2, c 2, 5 distortion coefficients

cv::Mat camera_matrix(const StereoVoConfig& c) {
  return (cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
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
      vo.async_ = std::make_unique<AsyncBackEnd>(std::move(*ba), !config.ba_host_thread);
    } else {
      vo.ba_.emplace(std::move(*ba));
    }
  }
  vo.size_buffers();
  return vo;
}

// Every per-frame buffer at its bound: live points max_features (a relocalization's candidates:
// the window's keyframes' too), window landmarks those of two windows and the live ones.
void StereoVo::size_buffers() {
  const StereoVoConfig& c = config_;
  const auto features = static_cast<std::size_t>(c.max_features);
  const auto window = static_cast<std::size_t>(c.ba.window_keyframes);
  const std::size_t candidates = (window + 1) * features;
  const std::size_t levels = 2 * static_cast<std::size_t>(c.klt_levels + 1);  // images and their derivatives
  Scratch& s = scratch_;
  for (auto* v : {&s.p0, &s.p1, &s.pb, &s.guesses, &s.right, &s.back, &s.corners, &s.keyframe_pixels, &s.pixels, &s.inlier_pixels,
                  &s.projected})
    v->reserve(candidates);
  s.jacobian.create(2 * static_cast<int>(candidates), kProjectPointsJacobianCols, CV_64F);
  for (auto* v : {&s.st1, &s.st2}) v->reserve(candidates);
  s.err.reserve(candidates), s.right_columns.reserve(candidates);
  s.world.reserve(candidates), s.inlier_world.reserve(candidates);
  s.inliers.reserve(candidates), s.relocalization_inliers.reserve(candidates);
  for (auto* v : {&points_, &s.tracked, &s.relocalization, &s.unseen}) v->reserve(candidates);
  s.ids.reserve(candidates);
  const int cell = c.min_distance_px;
  s.occupied.reserve(static_cast<std::size_t>((c.width_px / cell + 1) * (c.height_px / cell + 1)));
  s.candidates.reserve(static_cast<std::size_t>(c.width_px) * static_cast<std::size_t>(c.height_px));  // a flat maximum passes whole
  s.pyramid.reserve(levels), prev_pyramid_.reserve(levels);
  s.rvec.create(3, 1, CV_64F), s.tvec.create(3, 1, CV_64F);
  s.K = camera_matrix(c);
  for (Snapshot* snap : {&last_good_, &snapshot_}) snap->points.reserve(features), snap->pyramid.reserve(levels);
  views_.reserve(window, features, levels);
  snapshot_.window.reserve(window, features, levels);
  window_landmarks_.reserve(window_landmark_capacity());
  posted_.reserve(2 * window + 1);
}

Status StereoVo::reset(const Eigen::Isometry3d& T_world_cam) {
  if (!T_world_cam.matrix().allFinite()) return make_error(ErrorCode::kInvalidArgument, "stereo_vo: non-finite start pose");
  pose_ = T_world_cam;
  has_pose_ = true;
  first_ = true;
  points_.clear();
  prev_pyramid_.clear();
  clear_back_end();
  drop_snapshot();
  last_good_.points.clear(), last_good_.pyramid.clear();
  last_good_.t_s = -1.0;
  last_good_.anchor = PoseCovariance::Zero();
  frame_index_ = last_keyframe_ = 0;
  has_last_t_ = false;
  return {};
}

Status StereoVo::add_imu(double t_s, const Eigen::Vector3d& accel_body_mps2, const Eigen::Vector3d& rate_body_radps) {
  if (config_.imu) {
    if (auto s = imu_.add(t_s, accel_body_mps2, rate_body_radps); !s) return s;
  } else if (!accel_body_mps2.allFinite()) {
    return make_error(ErrorCode::kInvalidArgument, "imu: non-finite sample");
  }
  return gyro_.add(t_s, rate_body_radps);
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

void StereoVo::fill_tracks(VoFrame* out) const {
  for (const MapPoint& p : points_) {
    VoTrack t;
    t.id = p.id;
    t.uv = Eigen::Vector2f(p.uv.x, p.uv.y);
    t.point_world = Eigen::Vector3f(p.world.x, p.world.y, p.world.z);
    t.created = p.created;
    t.inlier = !p.created && !out->lost;
    out->tracks.push_back(t);
  }
}

// The last measured frame's map (copied into buffers kept, not reallocated).
void StereoVo::remember_last_good(const std::vector<cv::Mat>& pyramid, double t_s) {
  last_good_.points = points_;
  last_good_.pyramid = pyramid;
  last_good_.t_s = t_s;
  last_good_.anchor = anchor_cov_;
}

// A loss: the last measured frame's map and the window's keyframe views are what to
// relocalize against.
void StereoVo::take_snapshot() {
  snapshot_.points = last_good_.points;
  snapshot_.pyramid = last_good_.pyramid;
  snapshot_.t_s = last_good_.t_s;
  snapshot_.anchor = last_good_.anchor;
  snapshot_.window = views_;
  recovering_ = true;
}

void StereoVo::drop_snapshot() {
  snapshot_.points.clear(), snapshot_.pyramid.clear();  // the images released, the capacity kept
  snapshot_.window.clear();
  recovering_ = false;
}

// The map from before the loss, tracked into this frame (KLT starting where the prediction
// projects each point, the backward check mirroring that start): the last measured frame's
// points from its image, then the window's landmarks it did not hold, each from the newest
// window keyframe that observed it; at most max_features, in that order.
void StereoVo::relocalization_points(const std::vector<cv::Mat>& pyramid, const Eigen::Isometry3d& predicted,
                                     std::vector<MapPoint>* found) {
  const Snapshot& s = snapshot_;
  found->clear();
  track(s.points, s.pyramid, pyramid, predicted, found, BackwardStart::kMirroredPrediction);
  std::vector<std::int64_t>& taken = scratch_.ids;
  taken.clear();
  for (const MapPoint& p : s.points) taken.push_back(p.id);
  std::sort(taken.begin(), taken.end());
  for (std::size_t k = s.window.size(); config_.relocalize_window && k-- > 0;) {
    const KeyframeView& v = s.window.at(k);
    std::vector<MapPoint>& unseen = scratch_.unseen;
    unseen.clear();
    for (const MapPoint& p : v.points)
      if (!std::binary_search(taken.begin(), taken.end(), p.id)) unseen.push_back(p);
    track(unseen, v.pyramid, pyramid, predicted, found, BackwardStart::kMirroredPrediction);
    for (const MapPoint& p : unseen) taken.push_back(p.id);
    std::sort(taken.begin(), taken.end());
  }
  if (found->size() > static_cast<std::size_t>(config_.max_features)) found->resize(static_cast<std::size_t>(config_.max_features));
  for (MapPoint& p : *found) p.created = false;
}

// While recovering from a loss: the map from before it (relocalization_points), measured. A
// pose consistent with the prediction since that measurement replaces this frame's tracks
// (the map rebuilt while lost is dropped, and with it the error the prediction made while
// lost). The snapshot expires relocalize_s after its frame.
bool StereoVo::relocalize(const std::vector<cv::Mat>& pyramid, const Eigen::Isometry3d& predicted, double t_s,
                          Eigen::Isometry3d* T, std::vector<int>* inliers) {
  if (t_s - snapshot_.t_s > config_.relocalize_s) {
    drop_snapshot();
    return false;
  }
  std::vector<MapPoint>& old = scratch_.relocalization;
  relocalization_points(pyramid, predicted, &old);
  Eigen::Isometry3d Tr;
  std::vector<int>& in = scratch_.relocalization_inliers;
  std::optional<PoseCovariance> cov;
  if (!measure(old, predicted, &Tr, &in, &cov) || !prior_.consistent_since_measured(Tr, t_s)) return false;
  *T = Tr;
  inliers->swap(in);
  points_.swap(old);
  measurement_cov_ = cov;
  anchor_cov_ = snapshot_.anchor;
  ++reset_counter_;
  drop_snapshot();
  clear_back_end();
  return true;
}

// Initializing: the first stereo pair with min_inliers triangulated points starts the map.
void StereoVo::initialize(const cv::Mat& left, const cv::Mat& right, double t_s, VoFrame* out) {
  const StereoVoConfig& c = config_;
  prior_.reset(pose_, t_s);
  points_.clear();
  out->triangulated = add_points(left, right, c.max_features);
  first_ = out->triangulated < c.min_inliers;
  out->initializing = first_;
  out->keyframe = !first_;
  if (first_) {
    points_.clear(), out->triangulated = 0;
    return;
  }
  ++reset_counter_;
  init_frame_ = frame_index_;
  anchor_cov_ = last_measured_cov_ = PoseCovariance::Zero();
  last_measured_t_ = t_s;
}

// A frame with a map: tracked, measured (or relocalized against the map from before a loss),
// new points where too few were matched; lost when no pose could be measured.
void StereoVo::track_and_measure(const cv::Mat& left, const cv::Mat& right, const std::vector<cv::Mat>& pyramid, double t_s,
                                 VoFrame* out) {
  const StereoVoConfig& c = config_;
  if (c.motion_prior) out->gyro_predicted = predict_rotation(t_s);
  const Eigen::Isometry3d predicted = c.motion_prior ? prior_.predict(t_s) : pose_;
  scratch_.tracked.clear();
  track(points_, prev_pyramid_, pyramid, predicted, &scratch_.tracked);
  points_.swap(scratch_.tracked);
  out->tracked = static_cast<int>(points_.size());
  Eigen::Isometry3d T;
  std::vector<int>& inliers = scratch_.inliers;
  bool measured = measure(points_, predicted, &T, &inliers, &measurement_cov_) &&
                  (T.translation() - pose_.translation()).norm() <= c.max_step_m;
  if (measured && c.motion_prior && !prior_.consistent(T, t_s)) {
    measured = false;
    out->rejected_jump = true;
  }
  if (recovering_ && relocalize(pyramid, predicted, t_s, &T, &inliers)) {
    measured = true;
    out->rejected_jump = false;
    out->relocalized = true;
  }
  if (measured) {
    // Relocalized: the prior's anchor chain lives in the rebuilt map; move it by the same
    // correction, so the velocity is not the correction divided by a frame.
    if (out->relocalized) prior_.correct(T * predicted.inverse());
    pose_ = T;
    prior_.measured(T, t_s);
    keep_inliers(inliers);
    score_inliers(T);
    out->matched = static_cast<int>(points_.size());
    if (out->matched < c.keyframe_min_matched) {
      out->triangulated = add_points(left, right, c.max_features - out->matched);
      out->keyframe = out->triangulated > 0;
    }
  } else {
    // Lost: take the prediction, drop the tracks, rebuild the map here at that pose; the
    // last measured frame's map and the window's keyframe views are kept to relocalize
    // against (relocalize_s).
    out->lost = true;
    if (!recovering_ && c.motion_prior && c.relocalize_s > 0 && last_good_.t_s >= 0) take_snapshot();
    pose_ = predicted;
    prior_.anchored(predicted, t_s);
    points_.clear();
    out->triangulated = add_points(left, right, c.max_features);
    out->keyframe = out->triangulated > 0;
  }
  if (!out->lost && !recovering_) remember_last_good(pyramid, t_s);
}

Result<VoFrame> StereoVo::process(const cv::Mat& left, const cv::Mat& right, double t_s) {
  VoFrame out;
  if (auto s = run_frame(left, right, t_s, &out, false); !s) return make_error(s.error().code, s.error().message);
  return out;
}

Status StereoVo::check_input(const cv::Mat& left, const cv::Mat& right, double t_s) const {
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
  return {};
}

// A fresh frame in *out, its vectors emptied with their capacity kept (and reserved at their
// bounds, for a frame that is reused).
void StereoVo::start_frame(double t_s, VoFrame* out, bool reserve) const {
  std::vector<VoLandmark> landmarks = std::move(out->landmarks);
  std::vector<VoTrack> tracks = std::move(out->tracks);
  *out = VoFrame{};
  landmarks.clear(), tracks.clear();
  if (reserve) {
    landmarks.reserve(window_landmark_capacity() + static_cast<std::size_t>(config_.max_features));
    tracks.reserve(static_cast<std::size_t>(config_.max_features));
  }
  out->landmarks = std::move(landmarks);
  out->tracks = std::move(tracks);
  out->t_s = t_s;
}

Status StereoVo::process(const cv::Mat& left, const cv::Mat& right, double t_s, VoFrame* out) {
  return run_frame(left, right, t_s, out, true);
}

Status StereoVo::run_frame(const cv::Mat& left, const cv::Mat& right, double t_s, VoFrame* out, bool reuse) {
  const StereoVoConfig& c = config_;
  if (auto s = check_input(left, right, t_s); !s) return s;
  const Stopwatch front;
  start_frame(t_s, out, reuse);
  for (MapPoint& p : points_) p.created = false;
  ++frame_index_;
  measurement_cov_.reset();
  if (async_) {
    if (std::optional<BackEndResult> r = async_->take()) {
      out->ba = r->summary;
      out->ba_applied = apply(*r, false, out);
    }
  }
  std::vector<cv::Mat>& pyramid = scratch_.pyramid;
  pyramid.clear();  // this frame's images are new ones: the old ones may be held by the snapshots and views
  {
    const ScopedLibraryCall call(probe_, LibraryCall::kBuildPyramid);
    // Never level 0 = the caller's image (OpenCV's reuse of a bordered ROI): the caller may
    // overwrite it while the views and snapshots keep this pyramid.
    cv::buildOpticalFlowPyramid(left, pyramid, cv::Size(c.klt_window_px, c.klt_window_px), c.klt_levels, true,
                                cv::BORDER_REFLECT_101, cv::BORDER_CONSTANT, false);
  }
  if (first_) {
    initialize(left, right, t_s, out);
  } else {
    track_and_measure(left, right, pyramid, t_s, out);
  }
  fill_covariance(t_s, out);
  if (out->triangulated > 0 && frame_index_ != init_frame_) anchor_cov_ = out->pose_covariance;  // new points inherit its uncertainty
  out->T_world_cam = pose_;
  fill_tracks(out);
  out->front_end_s = front.elapsed_s();
  const bool back_end = ba_ || async_;
  if (back_end && (out->lost || out->initializing)) {
    clear_back_end();
  } else if (back_end && (out->keyframe || frame_index_ - last_keyframe_ >= c.ba_keyframe_interval)) {
    run_back_end(left, right, pyramid, out);
  }
  out->reset_counter = reset_counter_;
  out->landmarks_updated = out->keyframe || out->back_end_s > 0;
  if (out->landmarks_updated) fill_landmarks(out);
  prev_pyramid_.swap(pyramid);
  last_t_ = t_s;
  has_last_t_ = true;
  return {};
}

}  // namespace apace

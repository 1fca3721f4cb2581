// The stereo VO's side of its back end (see stereo_vo.hpp): keyframe jobs, applying their
// results, the window's keyframe views and landmarks, in buffers sized at create().
#include <algorithm>
#include <cassert>
#include <cmath>

#include "apace/core/stopwatch.hpp"
#include "apace/vio/stereo_vo.hpp"

namespace apace {
namespace {

const Eigen::Vector3d* find_refined(const std::vector<std::pair<std::int64_t, Eigen::Vector3d>>& refined, std::int64_t id) {
  const auto it = std::lower_bound(refined.begin(), refined.end(), id, [](const auto& e, std::int64_t v) { return e.first < v; });
  return it != refined.end() && it->first == id ? &it->second : nullptr;
}

}  // namespace

void StereoVo::ViewRing::reserve(std::size_t capacity, std::size_t points, std::size_t levels) {
  slots_.resize(capacity);
  for (KeyframeView& v : slots_) v.points.reserve(points), v.pyramid.reserve(levels);
}

// The newest view goes into the next slot (the oldest's, when full), its buffers reused.
void StereoVo::ViewRing::push(const std::vector<cv::Mat>& pyramid, const std::vector<MapPoint>& points) {
  if (slots_.empty()) return;
  KeyframeView* slot = nullptr;
  if (size_ < slots_.size()) {
    slot = &slots_[(head_ + size_++) % slots_.size()];
  } else {
    slot = &slots_[head_];
    head_ = (head_ + 1) % slots_.size();
  }
  slot->pyramid = pyramid;
  slot->points = points;
}

void StereoVo::ViewRing::clear() noexcept {
  for (KeyframeView& v : slots_) v.pyramid.clear(), v.points.clear();  // the images released, the capacity kept
  head_ = size_ = 0;
}

// This frame as a keyframe job (job_): its tracks' pixels, their right-image columns (stereo
// KLT again for the tracked ones) and their map points as first estimates.
void StereoVo::make_job(const cv::Mat& left, const cv::Mat& right, double t_s) {
  std::vector<cv::Point2f>& tracked = scratch_.keyframe_pixels;
  tracked.clear();
  for (const MapPoint& p : points_) tracked.push_back(p.uv);
  right_columns(left, right, tracked, &scratch_.right_columns);
  const std::vector<float>& ur = scratch_.right_columns;
  BackEndJob& job = job_;
  job.keyframe_id = frame_index_;
  job.T_world_cam = pose_;
  job.epoch = epoch_;
  job.observations.clear();
  job.initial_landmarks.clear();
  job.imu.reset();
  // No-ops once grown: the three job buffers circulating through the back end (post swaps
  // them) each get their capacity the first time they come here.
  job.observations.reserve(static_cast<std::size_t>(config_.max_features));
  job.initial_landmarks.reserve(static_cast<std::size_t>(config_.max_features));
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const MapPoint& p = points_[i];
    BaObservation o;
    o.landmark_id = p.id;
    o.uv_left = Eigen::Vector2d(p.uv.x, p.uv.y);
    o.u_right = p.created ? static_cast<double>(p.u_right) : static_cast<double>(ur[i]);
    job.observations.push_back(o);
    job.initial_landmarks.emplace_back(p.id, Eigen::Vector3d(p.world.x, p.world.y, p.world.z));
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
    job.imu = motion;
  }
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
  assert(std::is_sorted(r.landmarks.begin(), r.landmarks.end(), [](const auto& a, const auto& b) { return a.first < b.first; }));
  const Eigen::Isometry3d delta = r.T_after * r.T_before.inverse();
  pose_ = r.keyframe_id == frame_index_ ? r.T_after : delta * pose_;
  prior_.correct(delta);
  if (r.has_imu_state) imu_bias_ = r.imu_state.bias;
  keep_window_landmarks(r.landmarks);
  if (r.summary.has_covariance) anchor_cov_ = gauge_covariance(r.keyframe_id) + r.summary.newest_pose_covariance;
  move_views(delta, r.landmarks);
  const Eigen::Isometry3d T_cw = pose_.inverse();
  std::size_t kept = 0;
  for (std::size_t i = 0; i < points_.size(); ++i) {
    MapPoint p = points_[i];
    follow_correction(delta, r.landmarks, &p);
    const Eigen::Vector3d pc = T_cw * Eigen::Vector3d(p.world.x, p.world.y, p.world.z);
    const double du = config_.fx * pc.x() / pc.z() + config_.cx - p.uv.x, dv = config_.fy * pc.y() / pc.z() + config_.cy - p.uv.y;
    const double limit = config_.ransac_reprojection_px;
    if (!cull || (pc.z() > 0 && du * du + dv * dv <= limit * limit)) points_[kept++] = p;
  }
  points_.erase(points_.begin() + static_cast<std::ptrdiff_t>(kept), points_.end());
  return true;
}

// The window's landmarks now: refined positions; the ones it dropped are not published again.
void StereoVo::keep_window_landmarks(const RefinedLandmarks& refined) {
  std::size_t kept = 0;
  for (const VoLandmark& l : window_landmarks_) {
    const Eigen::Vector3d* x = find_refined(refined, l.id);
    if (!x) continue;
    window_landmarks_[kept] = l;
    window_landmarks_[kept++].position_world = *x;
  }
  window_landmarks_.erase(window_landmarks_.begin() + static_cast<std::ptrdiff_t>(kept), window_landmarks_.end());
}

// A point follows a back-end result: its refined position, or, not refined (triangulated from
// a pose of the uncorrected map; threaded: at a frame after the keyframe was posted), moved
// with that pose's correction.
void StereoVo::follow_correction(const Eigen::Isometry3d& delta, const RefinedLandmarks& refined, MapPoint* p) {
  const Eigen::Vector3d* r = find_refined(refined, p->id);
  const Eigen::Vector3d x = r ? *r : delta * Eigen::Vector3d(p->world.x, p->world.y, p->world.z);
  p->world = cv::Point3f(static_cast<float>(x.x()), static_cast<float>(x.y()), static_cast<float>(x.z()));
}

// The window keyframes' points follow a result as the live ones do.
void StereoVo::move_views(const Eigen::Isometry3d& delta, const RefinedLandmarks& refined) {
  for (std::size_t i = 0; i < views_.size(); ++i)
    for (MapPoint& p : views_.at(i).points) follow_correction(delta, refined, &p);
}

// On keyframes: the live points, then the window's other landmarks in id order (see the
// header comment); the live ones are entered in the window's set.
void StereoVo::fill_landmarks(VoFrame* out) {
  std::vector<std::int64_t>& live = scratch_.ids;
  live.clear();
  for (const MapPoint& p : points_) live.push_back(p.id);
  std::sort(live.begin(), live.end());
  const bool back_end = ba_ || async_;
  for (const MapPoint& p : points_) {
    VoLandmark l;
    l.id = p.id;
    l.position_world = Eigen::Vector3d(p.world.x, p.world.y, p.world.z);
    l.depth_sigma_m = p.depth_sigma_m;
    l.reprojection_px = p.measured > 0 ? std::sqrt(static_cast<double>(p.sq_error_px2) / p.measured) : 0.0;
    l.observations = p.seen;
    out->landmarks.push_back(l);
    if (!back_end) continue;
    const auto it = std::lower_bound(window_landmarks_.begin(), window_landmarks_.end(), l.id,
                                     [](const VoLandmark& w, std::int64_t id) { return w.id < id; });
    if (it != window_landmarks_.end() && it->id == l.id) {
      *it = l;
    } else if (window_landmarks_.size() < window_landmark_capacity() || drop_oldest_held_landmark(live)) {
      window_landmarks_.insert(std::lower_bound(window_landmarks_.begin(), window_landmarks_.end(), l.id,
                                                [](const VoLandmark& w, std::int64_t id) { return w.id < id; }),
                               l);
    }
  }
  for (const VoLandmark& l : window_landmarks_)
    if (!std::binary_search(live.begin(), live.end(), l.id)) out->landmarks.push_back(l);
}

// The window's set at its bound (results not coming back, or not usable, while keyframes add
// points): the held landmark with the smallest id (the oldest track) makes room; false when
// every one is live.
bool StereoVo::drop_oldest_held_landmark(const std::vector<std::int64_t>& live) {
  for (auto it = window_landmarks_.begin(); it != window_landmarks_.end(); ++it) {
    if (std::binary_search(live.begin(), live.end(), it->id)) continue;
    window_landmarks_.erase(it);
    return true;
  }
  return false;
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
  make_job(left, right, out->t_s);
  const auto remember = [&] {  // the keyframe entered the window: its gauge covariance may be asked for
    const PoseCovariance P = frame_index_ == init_frame_ ? PoseCovariance::Zero() : out->pose_covariance;  // the map's origin
    if (posted_.empty()) epoch_first_cov_ = P;
    posted_.emplace_back(frame_index_, P);
    keep_imu_since(out->t_s);
    const std::size_t keep = 2 * static_cast<std::size_t>(config_.ba.window_keyframes);
    if (posted_.size() > keep) posted_.erase(posted_.begin(), posted_.end() - static_cast<std::ptrdiff_t>(keep));
    views_.push(pyramid, points_);
  };
  if (async_) {
    out->ba_posted = async_->post(job_);
    if (out->ba_posted) remember();
  } else {
    remember();
    const BackEndResult r = run_back_end_job(*ba_, job_);
    const std::size_t before = points_.size();
    out->ba = r.summary;
    out->ba_applied = apply(r, true, out);
    out->ba.culled = static_cast<int>(before - points_.size());
  }
  out->back_end_s = back.elapsed_s();
}

}  // namespace apace

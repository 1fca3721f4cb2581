// Visual odometry behind the OdometrySource seam (see visual_odometry_source.hpp).
#include "apace/rt/visual_odometry_source.hpp"

#include <algorithm>
#include <cmath>

namespace apace::rt {

namespace {
constexpr double kNominalVelocityVar_m2ps2 = 0.5 * 0.5;  // no two measurements to difference
}  // namespace

Result<std::unique_ptr<VisualOdometrySource>> VisualOdometrySource::create(std::unique_ptr<StereoFrameSource> frames,
                                                                           const StereoCalibration& calibration,
                                                                           const Eigen::Isometry3d& T_world_body_start,
                                                                           const StereoVoConfig& vo) {
  if (!frames) return make_error(ErrorCode::kInvalidArgument, "visual odometry: no frame source");
  auto rect = StereoRectifier::create(calibration);
  if (!rect) return Unexpected<Error>{rect.error()};
  StereoVoConfig config = rect->vo_config(vo);
  config.R_body_cam = rect->T_body_left().linear();  // the rectified left camera in the body (and IMU) frame
  config.p_body_cam_m = rect->T_body_left().translation();
  auto est = StereoVo::create(config);
  if (!est) return Unexpected<Error>{est.error()};
  if (auto s = est->reset(T_world_body_start * rect->T_body_left()); !s) return Unexpected<Error>{s.error()};
  return std::unique_ptr<VisualOdometrySource>(
      new VisualOdometrySource(std::move(frames), std::move(*est), std::move(*rect), T_world_body_start));
}

VisualOdometrySource::VisualOdometrySource(std::unique_ptr<StereoFrameSource> frames, StereoVo vo,
                                           StereoRectifier rectifier, const Eigen::Isometry3d& T_world_body_start)
    : frames_(std::move(frames)),
      vo_(std::move(vo)),
      rectifier_(std::move(rectifier)),
      T_world_body_start_(T_world_body_start),
      T_left_body_(rectifier_.T_body_left().inverse()) {
  if (!rectifier_.identity()) {
    rect_left_.create(rectifier_.height_px(), rectifier_.width_px(), CV_8UC1);
    rect_right_.create(rectifier_.height_px(), rectifier_.width_px(), CV_8UC1);
  }
}

void VisualOdometrySource::add_imu(std::uint64_t stamp_ns, const double accel_body_mps2[3], const double rate_body_radps[3],
                                   std::uint64_t now_ns) noexcept {
  if (!have_last_ || stamp_ns < first_stamp_ns_) return;
  if (stamp_ns > now_ns + kMaxGyroLead_ns) {  // from the future: taken, it would refuse every true sample after it
    ++gyro_rejected_;
    return;
  }
  const double t_s = static_cast<double>(stamp_ns - first_stamp_ns_) * 1e-9;
  const Eigen::Vector3d w(rate_body_radps[0], rate_body_radps[1], rate_body_radps[2]);
  const Eigen::Vector3d a(accel_body_mps2[0], accel_body_mps2[1], accel_body_mps2[2]);
  try {
    if (vo_.add_imu(t_s, a, w)) ++gyro_samples_;
    else ++gyro_rejected_;
  } catch (const std::exception&) {  // the refusal's message could not be built
    ++gyro_rejected_;
  }
}

bool VisualOdometrySource::estimate(std::uint64_t now_ns, msg::Odometry& out) noexcept {
  if (failed_) return false;
  try {
    auto r = frames_->next(now_ns, frame_);
    if (!r) {
      failed_ = true, error_ = r.error();
      return false;
    }
    if (!*r) return frames_->device_lost() && publish_camera_down(now_ns, out);
    return process(out);
  } catch (const std::exception& e) {  // OpenCV or allocation failure: this source stops, the process reports it
    failed_ = true, error_ = Error{ErrorCode::kIoError, std::string("visual odometry: ") + e.what()};
    return false;
  }
}

// The last estimate, flagged lost, its position uncertainty grown by the nominal velocity over
// the time since: consumers see that the estimator has nothing, not a silent gap.
bool VisualOdometrySource::publish_camera_down(std::uint64_t now_ns, msg::Odometry& out) noexcept {
  if (!have_last_ || now_ns <= last_stamp_ns_) return false;
  camera_down_ = true;
  const Eigen::Quaterniond q = Eigen::Quaterniond(last_T_world_body_.linear()).normalized();
  out = msg::Odometry{};
  stamp(out.header, msg::kFrameMapEnu, ++seq_, now_ns);
  for (int d = 0; d < 3; ++d) out.position_m[d] = last_T_world_body_.translation()[d];
  out.orientation_xyzw[0] = q.x(), out.orientation_xyzw[1] = q.y(), out.orientation_xyzw[2] = q.z(), out.orientation_xyzw[3] = q.w();
  const double age_s = static_cast<double>(now_ns - last_stamp_ns_) * 1e-9;
  std::copy(std::begin(last_pose_covariance_), std::end(last_pose_covariance_), std::begin(out.pose_covariance));
  for (int d = 0; d < 3; ++d) {
    out.pose_covariance[7 * d] += kNominalVelocityVar_m2ps2 * age_s * age_s;
    out.velocity_covariance[4 * d] = kNominalVelocityVar_m2ps2;
  }
  out.reset_counter = last_.reset_counter;
  out.estimator_state = static_cast<std::uint8_t>(msg::EstimatorState::kLost);
  out.source = static_cast<std::uint8_t>(msg::OdometrySource::kVisualOdometry);
  return check(out) == Rejection::kNone;
}

bool VisualOdometrySource::process(msg::Odometry& out) {
  // A pair not newer than the last processed one (or older than the first) is skipped and
  // counted: the estimator needs strictly increasing time.
  if (have_last_ && frame_.stamp_ns <= last_stamp_ns_) {
    ++skipped_frames_;
    return false;
  }
  if (!have_last_) first_stamp_ns_ = frame_.stamp_ns;
  const double t_s = static_cast<double>(frame_.stamp_ns - first_stamp_ns_) * 1e-9;
  if (!rectifier_.identity()) {
    if (auto s = rectifier_.rectify(frame_.left, frame_.right, rect_left_, rect_right_); !s) {
      failed_ = true, error_ = s.error();
      return false;
    }
  }
  const cv::Mat& left = rectifier_.identity() ? frame_.left : rect_left_;
  const cv::Mat& right = rectifier_.identity() ? frame_.right : rect_right_;
  // Into a frame kept from call to call: its buffers are reused (StereoVo's allocation rule).
  VoFrame* fr = &work_;
  if (auto s = vo_.process(left, right, t_s, fr); !s) {
    failed_ = true, error_ = s.error();
    error_.message += " (pair stamp_ns " + std::to_string(frame_.stamp_ns) + ", previous " + std::to_string(last_stamp_ns_) +
                      ", first " + std::to_string(first_stamp_ns_) + ")";
    return false;
  }
  const bool first = !have_last_;
  const double dt = have_last_ ? static_cast<double>(frame_.stamp_ns - last_stamp_ns_) * 1e-9 : 0.0;
  const Eigen::Isometry3d T_wb = fr->T_world_cam * T_left_body_;
  ++frames_done_;
  if (fr->lost) ++lost_frames_;

  out = msg::Odometry{};
  stamp(out.header, msg::kFrameMapEnu, ++seq_, frame_.stamp_ns);
  const Eigen::Quaterniond q(T_wb.linear());
  const Eigen::Quaterniond qn = q.normalized();
  for (int d = 0; d < 3; ++d) out.position_m[d] = T_wb.translation()[d];
  out.orientation_xyzw[0] = qn.x(), out.orientation_xyzw[1] = qn.y(), out.orientation_xyzw[2] = qn.z(),
  out.orientation_xyzw[3] = qn.w();
  const bool measured = !fr->lost && !fr->initializing;
  if (measured && last_measured_ && !fr->relocalized && dt > 0) {  // a relocalization's step is no velocity
    const Eigen::Vector3d v = (T_wb.translation() - last_T_world_body_.translation()) / dt;
    const Eigen::AngleAxisd da(last_T_world_body_.linear().transpose() * T_wb.linear());
    const Eigen::Vector3d w = da.axis() * da.angle() / dt;
    for (int d = 0; d < 3; ++d) out.velocity_mps[d] = v[d], out.angular_velocity_radps[d] = w[d];
  }
  fill_covariances(*fr, measured, dt, out);
  out.reset_counter = fr->reset_counter;
  out.estimator_state = static_cast<std::uint8_t>(fr->initializing || (first && !fr->lost) ? msg::EstimatorState::kInitializing
                                                  : fr->lost         ? msg::EstimatorState::kLost
                                                                     : msg::EstimatorState::kTracking);
  out.source = static_cast<std::uint8_t>(msg::OdometrySource::kVisualOdometry);

  // A non-finite estimate is never published.
  if (check(out) != Rejection::kNone) {
    failed_ = true, error_ = Error{ErrorCode::kInfeasible, "visual odometry: non-finite estimate"};
    return false;
  }
  last_has_measurement_cov_ = measured && fr->has_measurement_covariance;
  if (last_has_measurement_cov_) last_measurement_position_cov_ = body_position_cov(*fr, fr->measurement_covariance);
  std::swap(last_, work_);
  have_last_ = true;
  camera_down_ = false;
  std::copy(std::begin(out.pose_covariance), std::end(out.pose_covariance), std::begin(last_pose_covariance_));
  last_measured_ = measured;
  last_T_world_body_ = T_wb;
  last_stamp_ns_ = frame_.stamp_ns;
  return true;
}

Eigen::Matrix3d VisualOdometrySource::body_position_cov(const VoFrame& fr, const PoseCovariance& camera) const {
  return body_pose_covariance(camera, fr.T_world_cam, T_left_body_).topLeftCorner<3, 3>();
}

void VisualOdometrySource::fill_covariances(const VoFrame& fr, bool measured, double dt, msg::Odometry& out) const {
  const PoseCovariance P = body_pose_covariance(fr.pose_covariance, fr.T_world_cam, T_left_body_);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) out.pose_covariance[6 * i + j] = P(i, j);
  Eigen::Matrix3d V = Eigen::Matrix3d::Identity() * kNominalVelocityVar_m2ps2;
  if (measured && fr.has_measurement_covariance && last_has_measurement_cov_ && dt > 0 && !fr.relocalized)
    V = (body_position_cov(fr, fr.measurement_covariance) + last_measurement_position_cov_) / (dt * dt);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out.velocity_covariance[3 * i + j] = V(i, j);
}

std::uint16_t VisualOdometrySource::landmark_batches() const noexcept {
  if (!have_last_ || camera_down_ || !last_.landmarks_updated) return 0;
  const std::size_t n = (last_.landmarks.size() + msg::kMaxLandmarks - 1) / msg::kMaxLandmarks;
  return static_cast<std::uint16_t>(std::clamp<std::size_t>(n, 1, kMaxLandmarkBatches));
}

void VisualOdometrySource::landmarks(std::uint64_t seq, std::uint32_t snapshot, std::uint16_t batch,
                                     msg::Landmarks& out) const noexcept {
  stamp(out.header, msg::kFrameMapEnu, seq, last_stamp_ns_);
  out.reset_counter = last_.reset_counter;
  out.snapshot = snapshot;
  out.batches = std::max<std::uint16_t>(1, landmark_batches());
  out.batch = std::min<std::uint16_t>(batch, static_cast<std::uint16_t>(out.batches - 1));
  out.count = 0;
  const std::size_t first = std::size_t{out.batch} * msg::kMaxLandmarks;
  for (std::size_t i = first; i < last_.landmarks.size() && out.count < msg::kMaxLandmarks; ++i) {
    const VoLandmark& l = last_.landmarks[i];
    msg::Landmark& m = out.landmarks[out.count++];
    for (int d = 0; d < 3; ++d) m.position_m[d] = l.position_world[d];
    m.id = static_cast<std::uint32_t>(l.id);
    m.depth_sigma_m = static_cast<float>(l.depth_sigma_m);
    m.reprojection_px = static_cast<float>(l.reprojection_px);
    m.observations = static_cast<std::uint16_t>(std::min(l.observations, 65535));
  }
}

void VisualOdometrySource::features(std::uint64_t seq, msg::Features& out) const noexcept {
  stamp(out.header, msg::kFrameCameraLeft, seq, last_stamp_ns_);
  out.image_stamp_ns = last_stamp_ns_;
  out.count = 0;
  if (!have_last_ || camera_down_) return;
  const Eigen::Isometry3d T_cam_world = last_.T_world_cam.inverse();
  const double fb = rectifier_.fx() * rectifier_.baseline_m();
  for (const VoTrack& t : last_.tracks) {
    if (out.count >= msg::kMaxFeatures) break;
    msg::Feature& f = out.features[out.count++];
    f.id = static_cast<std::uint32_t>(t.id);
    f.u_px = t.uv.x();
    f.v_px = t.uv.y();
    const double z = (T_cam_world * t.point_world.cast<double>()).z();
    f.disparity_px = z > 1e-3 ? static_cast<float>(fb / z) : -1.0f;
  }
}

}  // namespace apace::rt

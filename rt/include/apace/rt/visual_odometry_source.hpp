#pragma once
// The visual-odometry source of apace-vio: stereo pairs from a StereoFrameSource, the stereo
// VO of modules/vio (StereoVo) inside, odometry of the body in the map frame out. The map
// frame is fixed by a known start pose: the VO starts with the body at T_world_body_start
// (the scenario's start position and yaw, level) when the first pair arrives; the calibration's
// T_body_left carries the left-camera estimate to the body.
//
// Raw cameras: a calibration that is not already rectified (distortion, unequal intrinsics,
// rotated cameras) is rectified here. The StereoRectifier maps are computed once in create();
// every pair is remapped into buffers allocated there, and StereoVo runs on the rectified
// pair with the rectified intrinsics and baseline; the estimate is the rectified left
// camera's, carried to the body by T_body_left with the rectifying rotation folded in. An
// already rectified calibration skips the remap (pairs go to StereoVo as they arrive).
// Features_ pixels and disparities are in the rectified left image.
//
// Odometry_ per processed pair: pose (body FLU -> map ENU), velocity and body rates by finite
// differences between consecutive measured frames (zero after a lost frame), estimator_state
// tracking / lost (StereoVo's lost-state policy; the first pair builds the map: initializing),
// source = visual_odometry, reset_counter and pose covariance from StereoVo (carried from the
// left camera to the body), and a velocity covariance from the two measurements the velocity
// differences ((P1 + P2) / dt^2 of their PnP position covariances; nominal after a gap).
// While the camera is down (a V4L2 device that went away: StereoFrameSource::device_lost()),
// every call publishes the last estimate flagged lost (state kLost, zero velocity, position
// variance grown by the nominal velocity over the time since), and no features or landmarks.
// Features_: the live tracks of the last pair (left pixel, disparity from the map point's depth).
// Landmarks_: after a keyframe, StereoVo's landmarks in at most kMaxLandmarkBatches batches.
// Allocation: after warm-up project code here allocates nothing per pair (StereoVo's rule, its
// frame reused; the camera topic's pair copied into buffers kept); OpenCV's calls do (marked
// for a LibraryCallProbe, set_library_probe). The loop that calls it is not hard real-time.
#include <Eigen/Geometry>
#include <memory>
#include <string>

#include "apace/rt/odometry_source.hpp"
#include "apace/rt/stereo_frame_source.hpp"
#include "apace/vio/camera_calibration.hpp"
#include "apace/vio/stereo_rectification.hpp"
#include "apace/vio/stereo_vo.hpp"

namespace apace::rt {

class VisualOdometrySource final : public OdometrySource {
 public:
  static Result<std::unique_ptr<VisualOdometrySource>> create(std::unique_ptr<StereoFrameSource> frames,
                                                               const StereoCalibration& calibration,
                                                               const Eigen::Isometry3d& T_world_body_start,
                                                               const StereoVoConfig& vo = {});
  // Takes the next pair when there is one and fills `out` from its estimate; false when no new
  // pair was processed. A failure of the source or the estimator is kept in error().
  bool estimate(std::uint64_t now_ns, msg::Odometry& out) noexcept override;
  // The tracks of the last processed pair.
  void features(std::uint64_t seq, msg::Features& out) const noexcept;
  // Batches of landmarks the last processed pair has to publish (0: not a keyframe), and one
  // of them; `snapshot` numbers the set.
  static constexpr std::uint16_t kMaxLandmarkBatches = 4;
  std::uint16_t landmark_batches() const noexcept;
  void landmarks(std::uint64_t seq, std::uint32_t snapshot, std::uint16_t batch, msg::Landmarks& out) const noexcept;

  // An IMU sample of the body (FLU, the IMU taken as aligned with the body), stamped on the
  // frames' clock: its rate turns the prediction, and with the estimator's `imu` both go to the
  // back end. Samples before the first pair are dropped (its own prediction needs
  // none); a sample the estimator refuses (not after the previous one), or one stamped more
  // than kMaxGyroLead_ns after now_ns (the frames' clock), is counted.
  static constexpr std::uint64_t kMaxGyroLead_ns = 500'000'000;
  void add_imu(std::uint64_t stamp_ns, const double accel_body_mps2[3], const double rate_body_radps[3],
               std::uint64_t now_ns) noexcept;
  std::uint64_t gyro_samples() const noexcept { return gyro_samples_; }
  std::uint64_t gyro_rejected() const noexcept { return gyro_rejected_; }

  // Set when the frame source or the estimator failed (the source produces nothing more).
  const Error* error() const noexcept { return failed_ ? &error_ : nullptr; }
  bool finished() const noexcept { return frames_->finished(); }
  const StereoFrameSource& frame_source() const noexcept { return *frames_; }
  // The back end for the host's thread (StereoVoConfig::ba_host_thread), or nullptr.
  Worker* back_end_worker() noexcept { return vo_.back_end_worker(); }
  std::uint64_t frames() const noexcept { return frames_done_; }
  std::uint64_t lost_frames() const noexcept { return lost_frames_; }
  std::uint64_t rejected_frames() const noexcept { return frames_->rejected() + skipped_frames_; }
  // Marks the estimator's OpenCV calls for the probe (tests: their allocations told apart).
  void set_library_probe(LibraryCallProbe* probe) noexcept { vo_.set_library_probe(probe); }
  // The rectification in use (identity() for an already rectified calibration).
  const StereoRectifier& rectifier() const noexcept { return rectifier_; }

 private:
  VisualOdometrySource(std::unique_ptr<StereoFrameSource> frames, StereoVo vo, StereoRectifier rectifier,
                       const Eigen::Isometry3d& T_world_body_start);
  bool process(msg::Odometry& out);
  bool publish_camera_down(std::uint64_t now_ns, msg::Odometry& out) noexcept;
  Eigen::Matrix3d body_position_cov(const VoFrame& fr, const PoseCovariance& camera) const;
  void fill_covariances(const VoFrame& fr, bool measured, double dt, msg::Odometry& out) const;

  std::unique_ptr<StereoFrameSource> frames_;
  StereoVo vo_;
  StereoRectifier rectifier_;
  Eigen::Isometry3d T_world_body_start_;
  Eigen::Isometry3d T_left_body_;
  StereoFrame frame_;
  cv::Mat rect_left_, rect_right_;  // rectified pair (raw rig only), allocated in create()
  VoFrame last_;
  VoFrame work_;  // the frame being processed (swapped into last_ when published)
  bool have_last_ = false;
  bool last_measured_ = false;
  bool camera_down_ = false;  // the last odometry said so: no tracks to publish
  double last_pose_covariance_[36] = {};
  std::uint64_t gyro_samples_ = 0, gyro_rejected_ = 0;
  bool last_has_measurement_cov_ = false;
  Eigen::Matrix3d last_measurement_position_cov_ = Eigen::Matrix3d::Zero();
  Eigen::Isometry3d last_T_world_body_ = Eigen::Isometry3d::Identity();
  std::uint64_t first_stamp_ns_ = 0, last_stamp_ns_ = 0, seq_ = 0;
  std::uint64_t frames_done_ = 0, lost_frames_ = 0, skipped_frames_ = 0;
  bool failed_ = false;
  Error error_;
};

}  // namespace apace::rt

#pragma once
// Rectification of a raw stereo rig (distorted, unequal intrinsics, rotated cameras) into the
// rectified pinhole pair StereoVo takes, computed once at start-up from a StereoCalibration.
//
//   start-up   cv::stereoRectify (plumb_bob) or cv::fisheye::stereoRectify (equidistant) with
//              CALIB_ZERO_DISPARITY (both rectified cameras share the principal point) and
//              alpha = 0 (balance 0 for fisheye): the rectified image keeps only pixels both
//              raw cameras see, so no black border (whose edges would make false corners);
//              then cv::initUndistortRectifyMap into fixed-point maps (CV_16SC2 + CV_16UC1).
//              The rectified image has the raw image's size.
//   per pair   cv::remap (bilinear) of both images into caller-owned buffers, which are
//              allocated once (the first call when empty). cv::remap itself runs through
//              OpenCV's parallel_for_ (TBB in Debian's build), which makes a few small task
//              allocations per call (measured in docs/PERFORMANCE.md): no image buffers.
//
// Frames: the rectified left camera is the raw left camera rotated by R_rect_left
// (X_rect = R_rect_left X_raw, stereoRectify's R1); its pose in the body, T_body_left(), is
// the calibration's T_body_left with that rotation folded in, so an estimate of the
// rectified left camera carries to the body exactly. The rectified right camera sits
// baseline_m() along +x of the rectified left one, with the same orientation.
//
// An already rectified calibration (StereoCalibration::rectified()) gives identity(): no maps,
// the calibration's own intrinsics, baseline and T_body_left, and callers skip the remap.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <opencv2/core.hpp>

#include "apace/core/error.hpp"
#include "apace/vio/camera_calibration.hpp"
#include "apace/vio/stereo_vo.hpp"

namespace apace {

struct RectifierOptions {
  // stereoRectify's free scaling: 0 keeps only valid pixels (zoomed in), 1 keeps every raw
  // pixel (black borders). For fisheye it is the balance in [0, 1].
  double alpha = 0.0;
  // Fewer rectified pixels than this share with a raw image behind them (either camera): the
  // calibration is refused (distortion coefficients that fold the image, a bad R / T).
  double min_valid_share = 0.9;
  // Rectified focal length over the raw one outside this range: refused (coefficients that
  // fold or blow up the image).
  double min_zoom = 1.0 / 3.0, max_zoom = 3.0;
};

class StereoRectifier {
 public:
  static Result<StereoRectifier> create(const StereoCalibration& calibration, const RectifierOptions& options = {});

  // True for an already rectified calibration: rectify() is not needed (it copies).
  bool identity() const noexcept { return identity_; }
  int width_px() const noexcept { return width_px_; }
  int height_px() const noexcept { return height_px_; }
  // Rectified pinhole intrinsics (shared by both rectified cameras) and baseline.
  double fx() const noexcept { return fx_; }
  double fy() const noexcept { return fy_; }
  double cx() const noexcept { return cx_; }
  double cy() const noexcept { return cy_; }
  double baseline_m() const noexcept { return baseline_m_; }
  // X_rect_left = R_rect_left X_raw_left, X_rect_right = R_rect_right X_raw_right.
  const Eigen::Matrix3d& R_rect_left() const noexcept { return R_rect_left_; }
  const Eigen::Matrix3d& R_rect_right() const noexcept { return R_rect_right_; }
  // Pose of the rectified left camera in the body frame.
  const Eigen::Isometry3d& T_body_left() const noexcept { return T_body_left_; }
  // Pose of the rectified right camera in the body frame.
  Eigen::Isometry3d T_body_right() const noexcept;
  // StereoVo configuration with the rectified intrinsics and baseline (other settings from base).
  StereoVoConfig vo_config(const StereoVoConfig& base = {}) const noexcept;

  // Raw CV_8UC1 pair of the calibration's size -> rectified pair in left_out / right_out
  // (created with that size and type if they differ; must not share data with the inputs).
  Status rectify(const cv::Mat& left, const cv::Mat& right, cv::Mat& left_out, cv::Mat& right_out) const;

  // The fixed-point maps (empty for identity()): rectified pixel -> raw pixel.
  const cv::Mat& map_left_xy() const noexcept { return map_left_xy_; }
  const cv::Mat& map_left_frac() const noexcept { return map_left_frac_; }
  const cv::Mat& map_right_xy() const noexcept { return map_right_xy_; }
  const cv::Mat& map_right_frac() const noexcept { return map_right_frac_; }

 private:
  StereoRectifier() = default;

  bool identity_ = true;
  int width_px_ = 0, height_px_ = 0;
  double fx_ = 0, fy_ = 0, cx_ = 0, cy_ = 0, baseline_m_ = 0;
  Eigen::Matrix3d R_rect_left_ = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d R_rect_right_ = Eigen::Matrix3d::Identity();
  Eigen::Isometry3d T_body_left_ = Eigen::Isometry3d::Identity();
  cv::Mat map_left_xy_, map_left_frac_, map_right_xy_, map_right_frac_;
};

}  // namespace apace

#pragma once
// Stereo camera calibration in an OpenCV FileStorage YAML (config/camera_calibration.yaml):
// intrinsics of both cameras, the stereo extrinsic (R, T: a point X in the left camera frame
// is R X + T in the right camera frame, the convention of cv::stereoCalibrate) and the
// body-to-camera extrinsic of the left camera (T_body_left: a left-camera point to the body
// FLU frame, 4x4 homogeneous). Camera frames are OpenCV optical frames.
//
// Loaded strictly: every key below is required, any other top-level key is an error naming
// it, matrices must have the stated shape and finite values. StereoVo takes rectified pairs,
// so the loader also requires what a rectified, undistorted pair means (zero distortion, equal
// camera matrices, R = I, T along -x); raw cameras must be rectified before (not done here).
//
//   image_width, image_height                  pixels
//   camera_matrix_left, camera_matrix_right    3x3 [fx 0 cx; 0 fy cy; 0 0 1]
//   distortion_coefficients_left/_right        1x5 (k1 k2 p1 p2 k3)
//   R (3x3), T (3x1, metres)                   stereo extrinsic, left -> right
//   T_body_left (4x4, metres)                  left camera pose in the body frame
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

#include "apace/core/error.hpp"
#include "apace/vio/stereo_vo.hpp"

namespace apace {

struct StereoCalibration {
  int width_px = 0;
  int height_px = 0;
  Eigen::Matrix3d K_left = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d K_right = Eigen::Matrix3d::Identity();
  Eigen::Matrix<double, 5, 1> dist_left = Eigen::Matrix<double, 5, 1>::Zero();
  Eigen::Matrix<double, 5, 1> dist_right = Eigen::Matrix<double, 5, 1>::Zero();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // left -> right
  Eigen::Vector3d T = Eigen::Vector3d::Zero();      // left -> right, metres
  Eigen::Isometry3d T_body_left = Eigen::Isometry3d::Identity();

  double baseline_m() const noexcept { return T.norm(); }
  // Pose of the right camera in the body frame.
  Eigen::Isometry3d T_body_right() const noexcept;
  // The StereoVo configuration with these intrinsics and baseline (other settings from base).
  StereoVoConfig vo_config(const StereoVoConfig& base = {}) const noexcept;
};

// Reads and checks the file; errors name the file and the key.
Result<StereoCalibration> load_stereo_calibration(const std::string& path);
// The same from YAML text (tests); source_name is used in error messages.
Result<StereoCalibration> parse_stereo_calibration(const std::string& text, const std::string& source_name);

}  // namespace apace

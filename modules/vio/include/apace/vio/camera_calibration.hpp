#pragma once
// Stereo camera calibration in an OpenCV FileStorage YAML (config/camera_calibration.yaml):
// intrinsics and distortion of both cameras, the stereo extrinsic (R, T: a point X in the left
// camera frame is R X + T in the right camera frame, the convention of cv::stereoCalibrate) and
// the body-to-camera extrinsic of the left camera (T_body_left: a left-camera point to the body
// FLU frame, 4x4 homogeneous). Camera frames are OpenCV optical frames.
//
// Loaded strictly: every key below is required unless marked optional, any other top-level
// key is an error naming it, matrices must have the stated shape and finite values, numbers
// must be in range. A raw (distorted, unrectified) rig is accepted: StereoRectifier
// (stereo_rectification.hpp) rectifies it at start-up. An already rectified rig (zero
// distortion, equal camera matrices, R = I, T = (-b, 0, 0)) is used as it is (rectified()).
//
//   image_width, image_height                  pixels, in [8, 8192]
//   camera_matrix_left, camera_matrix_right    3x3 [fx 0 cx; 0 fy cy; 0 0 1], fx, fy > 0,
//                                              principal point inside the image
//     (alias K1, K2)
//   distortion_coefficients_left/_right        1xN or Nx1: plumb_bob N = 4, 5 or 8
//     (alias D1, D2)                           (k1 k2 p1 p2 [k3 [k4 k5 k6]]), equidistant N = 4
//                                              (k1 k2 k3 k4, cv::fisheye)
//   distortion_model (optional)                plumb_bob (default; radtan, rational_polynomial
//                                              are the same model) | equidistant (fisheye)
//   R (3x3), T (3x1, metres)                   stereo extrinsic, left -> right: R a rotation
//                                              below 30 deg; the right camera mainly along +x
//                                              of the left (T.x < 0, |T.x| the largest
//                                              component), baseline in [1 mm, 5 m]
//   T_body_left (4x4, metres)                  left camera pose in the body frame
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

#include "apace/core/error.hpp"
#include "apace/vio/stereo_vo.hpp"

namespace apace {

enum class DistortionModel {
  kPlumbBob,     // OpenCV's pinhole model: radial (k1 k2 k3, rational k4 k5 k6) + tangential (p1 p2)
  kEquidistant,  // cv::fisheye: theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8)
};

struct StereoCalibration {
  using Distortion = Eigen::Matrix<double, 8, 1>;  // zero-padded; plumb_bob k1 k2 p1 p2 k3 k4 k5 k6

  int width_px = 0;
  int height_px = 0;
  DistortionModel distortion_model = DistortionModel::kPlumbBob;
  Eigen::Matrix3d K_left = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d K_right = Eigen::Matrix3d::Identity();
  Distortion dist_left = Distortion::Zero();   // equidistant: k1..k4 in the first four
  Distortion dist_right = Distortion::Zero();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // left -> right
  Eigen::Vector3d T = Eigen::Vector3d::Zero();      // left -> right, metres
  Eigen::Isometry3d T_body_left = Eigen::Isometry3d::Identity();

  double baseline_m() const noexcept { return T.norm(); }
  // True when the pair is already rectified and undistorted: plumb_bob with zero distortion,
  // equal camera matrices, R = I and T = (-b, 0, 0) (to 1e-9). Then no remap is needed.
  bool rectified() const noexcept;
  // Pose of the right camera in the body frame.
  Eigen::Isometry3d T_body_right() const noexcept;
  // The StereoVo configuration with the left camera's intrinsics and the baseline as they are
  // (other settings from base): right only for a rectified() rig; a raw rig's VO configuration
  // comes from StereoRectifier::vo_config.
  StereoVoConfig vo_config(const StereoVoConfig& base = {}) const noexcept;
};

// Reads and checks the file; errors name the file and the key.
Result<StereoCalibration> load_stereo_calibration(const std::string& path);
// The same from YAML text (tests); source_name is used in error messages.
Result<StereoCalibration> parse_stereo_calibration(const std::string& text, const std::string& source_name);

}  // namespace apace

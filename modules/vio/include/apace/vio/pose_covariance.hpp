#pragma once
// Pose covariances of the stereo VO, all over (camera or body position in the map frame, then a
// small rotation about the map axes), m^2 / rad^2: the layout of Odometry_.pose_covariance.
//
//   pnp_pose_covariance   a PnP measurement's: (J^T J)^-1 sigma^2 of the inliers' pixel
//                         residuals at the solution (sigma^2 their mean square, floored at
//                         min_sigma_px^2), moved from OpenCV's (rvec, tvec) to the layout above
//   body_pose_covariance  the camera's moved to the body (the lever arm couples rotation
//                         into position)
//   grown_pose_covariance an unmeasured (predicted) pose: variance grows by (rate * dt)^2
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

namespace apace {

using PoseCovariance = Eigen::Matrix<double, 6, 6>;

// rvec, tvec: world -> camera (OpenCV); K: 3x3 camera matrix; no distortion. nullopt when the
// inliers do not constrain all six degrees of freedom.
std::optional<PoseCovariance> pnp_pose_covariance(const std::vector<cv::Point3f>& world,
                                                  const std::vector<cv::Point2f>& pixels, const cv::Mat& K,
                                                  const cv::Mat& rvec, const cv::Mat& tvec, double min_sigma_px);
// The same from cv::projectPoints' outputs at (rvec, tvec), for a caller that makes that call
// itself (into buffers it keeps): the projections and the 2n x (3 rvec, 3 tvec, ...) Jacobian.
std::optional<PoseCovariance> pnp_pose_covariance_from_projection(const std::vector<cv::Point2f>& projected,
                                                                  const cv::Mat& jacobian,
                                                                  const std::vector<cv::Point2f>& pixels,
                                                                  const cv::Mat& rvec, const cv::Mat& tvec,
                                                                  double min_sigma_px);

PoseCovariance body_pose_covariance(const PoseCovariance& camera, const Eigen::Isometry3d& T_world_cam,
                                    const Eigen::Isometry3d& T_cam_body);

PoseCovariance grown_pose_covariance(const PoseCovariance& last, double dt_s, double position_rate_mps,
                                     double rotation_rate_radps);

}  // namespace apace

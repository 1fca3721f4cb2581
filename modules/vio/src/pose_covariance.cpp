// Pose covariances of the stereo VO (see pose_covariance.hpp).
#include "apace/vio/pose_covariance.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include <opencv2/calib3d.hpp>

namespace apace {
namespace {

Eigen::Matrix3d rotation_of(const Eigen::Vector3d& rvec) {
  const double a = rvec.norm();
  return a < 1e-15 ? Eigen::Matrix3d::Identity() : Eigen::AngleAxisd(a, rvec / a).toRotationMatrix();
}

// (camera centre in the world, rotation of R_wc relative to R_wc0 about the world axes) of an
// OpenCV world -> camera pose.
Eigen::Matrix<double, 6, 1> world_pose(const Eigen::Vector3d& r, const Eigen::Vector3d& t, const Eigen::Matrix3d& R_wc0) {
  const Eigen::Matrix3d R_cw = rotation_of(r);
  const Eigen::AngleAxisd d(R_cw.transpose() * R_wc0.transpose());
  Eigen::Matrix<double, 6, 1> g;
  g.head<3>() = -R_cw.transpose() * t;
  g.tail<3>() = d.axis() * d.angle();
  return g;
}

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

}  // namespace

std::optional<PoseCovariance> pnp_pose_covariance(const std::vector<cv::Point3f>& world,
                                                  const std::vector<cv::Point2f>& pixels, const cv::Mat& K,
                                                  const cv::Mat& rvec, const cv::Mat& tvec, double min_sigma_px) {
  if (world.size() < 4 || pixels.size() != world.size()) return std::nullopt;
  std::vector<cv::Point2f> projected;
  cv::Mat J;  // 2n x (3 rvec, 3 tvec, 2 f, 2 c, distortion)
  cv::projectPoints(world, rvec, tvec, K, cv::noArray(), projected, J);
  return pnp_pose_covariance_from_projection(projected, J, pixels, rvec, tvec, min_sigma_px);
}

std::optional<PoseCovariance> pnp_pose_covariance_from_projection(const std::vector<cv::Point2f>& projected,
                                                                  const cv::Mat& J, const std::vector<cv::Point2f>& pixels,
                                                                  const cv::Mat& rvec, const cv::Mat& tvec,
                                                                  double min_sigma_px) {
  const std::size_t n = pixels.size();
  if (n < 4 || projected.size() != n || J.type() != CV_64F || J.rows != static_cast<int>(2 * n) || J.cols < 6) {
    return std::nullopt;
  }
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  double sq = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    for (int row = 0; row < 2; ++row) {
      const double* j = J.ptr<double>(static_cast<int>(2 * i) + row);
      const Eigen::Map<const Eigen::Matrix<double, 6, 1>> ji(j);
      H += ji * ji.transpose();
    }
    const cv::Point2f e = projected[i] - pixels[i];
    sq += static_cast<double>(e.x) * e.x + static_cast<double>(e.y) * e.y;
  }
  const double dof = std::max(1.0, 2.0 * static_cast<double>(n) - 6.0);
  const double sigma2 = std::max(sq / dof, min_sigma_px * min_sigma_px);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(H);
  if (eig.info() != Eigen::Success || !(eig.eigenvalues().minCoeff() > 1e-9 * eig.eigenvalues().maxCoeff())) {
    return std::nullopt;
  }
  const Eigen::Matrix<double, 6, 6> cov_rt = sigma2 * H.inverse();
  // The layout change by central differences: OpenCV's rvec is not a world-frame perturbation.
  const Eigen::Vector3d r0(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2));
  const Eigen::Vector3d t0(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  const Eigen::Matrix3d R_wc0 = rotation_of(r0).transpose();
  Eigen::Matrix<double, 6, 6> G;
  constexpr double h = 1e-6;
  for (int k = 0; k < 6; ++k) {
    Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
    d[k] = h;
    G.col(k) = (world_pose(r0 + d.head<3>(), t0 + d.tail<3>(), R_wc0) - world_pose(r0 - d.head<3>(), t0 - d.tail<3>(), R_wc0)) /
               (2 * h);
  }
  PoseCovariance out = G * cov_rt * G.transpose();
  out = 0.5 * (out + out.transpose()).eval();
  if (!out.allFinite()) return std::nullopt;
  return out;
}

PoseCovariance body_pose_covariance(const PoseCovariance& camera, const Eigen::Isometry3d& T_world_cam,
                                    const Eigen::Isometry3d& T_cam_body) {
  // p_body = c + R_wc t_cb: a world-frame rotation dtheta moves it by dtheta x (R_wc t_cb).
  const Eigen::Vector3d lever = T_world_cam.linear() * T_cam_body.translation();
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Identity();
  A.block<3, 3>(0, 3) = -skew(lever);
  PoseCovariance out = A * camera * A.transpose();
  return 0.5 * (out + out.transpose());
}

PoseCovariance grown_pose_covariance(const PoseCovariance& last, double dt_s, double position_rate_mps,
                                     double rotation_rate_radps) {
  PoseCovariance out = last;
  const double dt = std::max(0.0, dt_s);
  for (int i = 0; i < 3; ++i) {
    out(i, i) += (position_rate_mps * dt) * (position_rate_mps * dt);
    out(i + 3, i + 3) += (rotation_rate_radps * dt) * (rotation_rate_radps * dt);
  }
  return out;
}

}  // namespace apace

// Start-up rectification maps and the per-pair remap (see stereo_rectification.hpp).
#include "apace/vio/stereo_rectification.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace apace {

namespace {
cv::Mat to_cv(const Eigen::Matrix3d& m) {
  cv::Mat c(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) c.at<double>(r, k) = m(r, k);
  return c;
}
Eigen::Matrix3d to_eigen3(const cv::Mat& c) {
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) m(r, k) = c.at<double>(r, k);
  return m;
}
cv::Mat distortion(const StereoCalibration& cal, const StereoCalibration::Distortion& d) {
  const int n = cal.distortion_model == DistortionModel::kEquidistant ? 4 : 8;
  cv::Mat c(1, n, CV_64F);
  for (int i = 0; i < n; ++i) c.at<double>(0, i) = d[i];
  return c;
}
// Share of rectified pixels whose raw source pixel lies inside the raw image.
double valid_share(const cv::Mat& mapx, const cv::Mat& mapy, int w, int h) {
  std::size_t inside = 0;
  const float xmax = static_cast<float>(w - 1), ymax = static_cast<float>(h - 1);
  for (int r = 0; r < mapx.rows; ++r) {
    const float* x = mapx.ptr<float>(r);
    const float* y = mapy.ptr<float>(r);
    for (int c = 0; c < mapx.cols; ++c)
      if (std::isfinite(x[c]) && std::isfinite(y[c]) && x[c] >= 0 && x[c] <= xmax && y[c] >= 0 && y[c] <= ymax) ++inside;
  }
  return static_cast<double>(inside) / static_cast<double>(mapx.total());
}
}  // namespace

Result<StereoRectifier> StereoRectifier::create(const StereoCalibration& cal, const RectifierOptions& options) {
  if (cal.width_px <= 0 || cal.height_px <= 0) return make_error(ErrorCode::kInvalidArgument, "rectification: empty image size");
  if (!(options.alpha >= 0.0 && options.alpha <= 1.0))
    return make_error(ErrorCode::kInvalidArgument, "rectification: alpha must be in [0, 1]");
  StereoRectifier s;
  s.width_px_ = cal.width_px;
  s.height_px_ = cal.height_px;
  if (cal.rectified()) {  // exactly today's behaviour: the calibration's numbers, no remap
    s.identity_ = true;
    s.fx_ = cal.K_left(0, 0), s.fy_ = cal.K_left(1, 1), s.cx_ = cal.K_left(0, 2), s.cy_ = cal.K_left(1, 2);
    s.baseline_m_ = cal.baseline_m();
    s.T_body_left_ = cal.T_body_left;
    return s;
  }
  s.identity_ = false;
  const cv::Size size(cal.width_px, cal.height_px);
  const cv::Mat K1 = to_cv(cal.K_left), K2 = to_cv(cal.K_right), R = to_cv(cal.R);
  const cv::Mat D1 = distortion(cal, cal.dist_left), D2 = distortion(cal, cal.dist_right);
  const cv::Mat T = (cv::Mat_<double>(3, 1) << cal.T.x(), cal.T.y(), cal.T.z());
  cv::Mat R1, R2, P1, P2, Q;
  cv::Mat mapx[2], mapy[2];
  const bool fisheye = cal.distortion_model == DistortionModel::kEquidistant;
  try {
    if (fisheye) {
      cv::fisheye::stereoRectify(K1, D1, K2, D2, size, R, T, R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY, size,
                                 options.alpha, 1.0);
      cv::fisheye::initUndistortRectifyMap(K1, D1, R1, P1, size, CV_32FC1, mapx[0], mapy[0]);
      cv::fisheye::initUndistortRectifyMap(K2, D2, R2, P2, size, CV_32FC1, mapx[1], mapy[1]);
    } else {
      cv::stereoRectify(K1, D1, K2, D2, size, R, T, R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY, options.alpha, size);
      cv::initUndistortRectifyMap(K1, D1, R1, P1, size, CV_32FC1, mapx[0], mapy[0]);
      cv::initUndistortRectifyMap(K2, D2, R2, P2, size, CV_32FC1, mapx[1], mapy[1]);
    }
  } catch (const cv::Exception& e) {
    return make_error(ErrorCode::kInvalidArgument, std::string("rectification: OpenCV refused the calibration: ") + e.what());
  }
  R1.convertTo(R1, CV_64F), R2.convertTo(R2, CV_64F), P1.convertTo(P1, CV_64F), P2.convertTo(P2, CV_64F);
  s.fx_ = P1.at<double>(0, 0), s.fy_ = P1.at<double>(1, 1), s.cx_ = P1.at<double>(0, 2), s.cy_ = P1.at<double>(1, 2);
  s.baseline_m_ = -P2.at<double>(0, 3) / P2.at<double>(0, 0);
  const double vertical_px = P2.at<double>(1, 3);
  if (!(std::isfinite(s.fx_) && std::isfinite(s.fy_) && s.fx_ > 0 && s.fy_ > 0 && std::isfinite(s.cx_) &&
        std::isfinite(s.cy_) && std::isfinite(s.baseline_m_) && s.baseline_m_ > 0))
    return make_error(ErrorCode::kInvalidArgument, "rectification: degenerate rectified camera (check R, T and the intrinsics)");
  if (std::abs(vertical_px) > 1e-6 * std::abs(P2.at<double>(0, 3)) + 1e-9 ||
      std::abs(P2.at<double>(0, 2) - s.cx_) > 1e-6)
    return make_error(ErrorCode::kInvalidArgument, "rectification: the rectified pair is not horizontal (check T)");
  // stereoRectify zooms to the common valid region; a zoom far from 1 means coefficients that
  // fold or blow up the image (a wrong model or a failed calibration), not a usable camera.
  const double zoom = s.fx_ / std::min(cal.K_left(0, 0), cal.K_right(0, 0));
  if (!(zoom >= options.min_zoom && zoom <= options.max_zoom))
    return make_error(ErrorCode::kInvalidArgument,
                      "rectification: the rectified focal length is " + std::to_string(zoom) +
                          " times the raw one, outside [" + std::to_string(options.min_zoom) + ", " +
                          std::to_string(options.max_zoom) +
                          "] (distortion_coefficients_left/right implausible for the distortion_model)");
  s.R_rect_left_ = to_eigen3(R1);
  s.R_rect_right_ = to_eigen3(R2);
  Eigen::Isometry3d T_raw_rect = Eigen::Isometry3d::Identity();
  T_raw_rect.linear() = s.R_rect_left_.transpose();
  s.T_body_left_ = cal.T_body_left * T_raw_rect;
  for (int i = 0; i < 2; ++i) {
    const double share = valid_share(mapx[i], mapy[i], cal.width_px, cal.height_px);
    if (share < options.min_valid_share)
      return make_error(ErrorCode::kInvalidArgument,
                        std::string("rectification: only ") + std::to_string(static_cast<int>(share * 100)) +
                            " % of the rectified " + (i == 0 ? "left" : "right") +
                            " image is seen by the raw camera (distortion_coefficients_" + (i == 0 ? "left" : "right") +
                            ", R or T inconsistent)");
  }
  try {
    cv::convertMaps(mapx[0], mapy[0], s.map_left_xy_, s.map_left_frac_, CV_16SC2);
    cv::convertMaps(mapx[1], mapy[1], s.map_right_xy_, s.map_right_frac_, CV_16SC2);
  } catch (const cv::Exception& e) {
    return make_error(ErrorCode::kInvalidArgument, std::string("rectification: ") + e.what());
  }
  return s;
}

Eigen::Isometry3d StereoRectifier::T_body_right() const noexcept {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(baseline_m_, 0.0, 0.0);
  return T_body_left_ * t;
}

StereoVoConfig StereoRectifier::vo_config(const StereoVoConfig& base) const noexcept {
  StereoVoConfig v = base;
  v.width_px = width_px_;
  v.height_px = height_px_;
  v.fx = fx_;
  v.fy = fy_;
  v.cx = cx_;
  v.cy = cy_;
  v.baseline_m = baseline_m_;
  return v;
}

Status StereoRectifier::rectify(const cv::Mat& left, const cv::Mat& right, cv::Mat& left_out, cv::Mat& right_out) const {
  const cv::Size size(width_px_, height_px_);
  if (left.type() != CV_8UC1 || right.type() != CV_8UC1 || left.size() != size || right.size() != size)
    return make_error(ErrorCode::kInvalidArgument, "rectification: expected a CV_8UC1 pair of " + std::to_string(width_px_) +
                                                       "x" + std::to_string(height_px_));
  if ((left_out.data && left_out.datastart == left.datastart) || (right_out.data && right_out.datastart == right.datastart))
    return make_error(ErrorCode::kInvalidArgument, "rectification: output shares the input's pixels");
  try {
    if (identity_) {
      left.copyTo(left_out);
      right.copyTo(right_out);
      return {};
    }
    cv::remap(left, left_out, map_left_xy_, map_left_frac_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
    cv::remap(right, right_out, map_right_xy_, map_right_frac_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  } catch (const cv::Exception& e) {
    return make_error(ErrorCode::kInvalidArgument, std::string("rectification: ") + e.what());
  }
  return {};
}

}  // namespace apace

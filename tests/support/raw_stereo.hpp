#pragma once
// Raw (distorted) camera images from the renderer's pinhole images, for tests of the raw-rig
// path: a map from each raw pixel to the pixel of a pinhole render of the same camera pose
// (the inverse of the plumb_bob distortion, cv::undistortPoints), for cv::remap.
#include <vector>

#include <opencv2/calib3d.hpp>

#include "apace/hil/renderer.hpp"
#include "apace/vio/camera_calibration.hpp"

namespace apace::testing {

// CV_32FC2 map of width x height: raw pixel -> render pixel.
inline cv::Mat raw_from_render_map(const Eigen::Matrix3d& K, const StereoCalibration::Distortion& dist, int width_px,
                                   int height_px, const PinholeCamera& render) {
  std::vector<cv::Point2f> px;
  px.reserve(static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px));
  for (int v = 0; v < height_px; ++v)
    for (int u = 0; u < width_px; ++u) px.emplace_back(static_cast<float>(u), static_cast<float>(v));
  cv::Mat Kc(3, 3, CV_64F), D(1, 8, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) Kc.at<double>(r, k) = K(r, k);
  for (int i = 0; i < 8; ++i) D.at<double>(0, i) = dist[i];
  const cv::Mat P = (cv::Mat_<double>(3, 3) << render.fx, 0, render.cx, 0, render.fy, render.cy, 0, 0, 1);
  std::vector<cv::Point2f> out;
  cv::undistortPoints(px, out, Kc, D, cv::noArray(), P,
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 40, 1e-9));
  return cv::Mat(out, true).reshape(2, height_px);
}

}  // namespace apace::testing

// The stereo VO's front end (see stereo_vo.hpp): corners, stereo matching, KLT tracking and
// the PnP measurement, in the scratch buffers sized at create().
#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "apace/vio/stereo_vo.hpp"

namespace apace {
namespace {

bool inside(const cv::Point2f& p, int w, int h, float margin) {
  return p.x >= margin && p.y >= margin && p.x <= static_cast<float>(w) - 1 - margin &&
         p.y <= static_cast<float>(h) - 1 - margin;
}

cv::TermCriteria klt_termination() { return cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01); }

}  // namespace

// Pose T_world_cam -> OpenCV's rvec/tvec (world -> camera), into the scratch.
void StereoVo::to_rvec_tvec(const Eigen::Isometry3d& T_wc) {
  const Eigen::Matrix3d R_cw = T_wc.linear().transpose();
  const Eigen::Vector3d t_cw = -R_cw * T_wc.translation();
  cv::Matx33d R;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R(i, j) = R_cw(i, j);
  {
    const ScopedLibraryCall call(probe_, LibraryCall::kRodrigues);
    cv::Rodrigues(R, scratch_.rvec);
  }
  for (int i = 0; i < 3; ++i) scratch_.tvec.at<double>(i) = t_cw[i];
}

Eigen::Isometry3d StereoVo::from_rvec_tvec() {
  cv::Matx33d R;
  {
    const ScopedLibraryCall call(probe_, LibraryCall::kRodrigues);
    cv::Rodrigues(scratch_.rvec, R);
  }
  Eigen::Matrix3d R_cw;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R_cw(i, j) = R(i, j);
  const cv::Mat& tvec = scratch_.tvec;
  const Eigen::Vector3d t_cw(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R_cw.transpose();
  T.translation() = -R_cw.transpose() * t_cw;
  return T;
}

// Stereo: left -> right, then right -> left from the forward results; the right image's column
// of each left pixel, NaN where the match fails a check (forward-backward, same row, depth range).
void StereoVo::right_columns(const cv::Mat& left, const cv::Mat& right, const std::vector<cv::Point2f>& pl,
                             std::vector<float>* out) {
  const StereoVoConfig& c = config_;
  Scratch& s = scratch_;
  out->assign(pl.size(), std::numeric_limits<float>::quiet_NaN());
  if (pl.empty()) return;
  const cv::Size win(c.klt_window_px, c.klt_window_px);
  {
    const ScopedLibraryCall call(probe_, LibraryCall::kOpticalFlow);
    cv::calcOpticalFlowPyrLK(left, right, pl, s.right, s.st1, s.err, win, c.klt_levels, klt_termination());
  }
  {
    const ScopedLibraryCall call(probe_, LibraryCall::kOpticalFlow);
    cv::calcOpticalFlowPyrLK(right, left, s.right, s.back, s.st2, s.err, win, c.klt_levels, klt_termination());
  }
  for (std::size_t i = 0; i < pl.size(); ++i) {
    if (!s.st1[i] || !s.st2[i]) continue;
    if (cv::norm(s.back[i] - pl[i]) > c.max_fb_error_px) continue;
    if (std::abs(s.right[i].y - pl[i].y) > c.max_stereo_dv_px) continue;
    const double disparity = static_cast<double>(pl[i].x - s.right[i].x);
    if (!(disparity > 0)) continue;
    const double z = c.fx * c.baseline_m / disparity;
    if (z < c.min_depth_m || z > c.max_depth_m) continue;
    (*out)[i] = s.right[i].x;
  }
}

// Corners above the absolute threshold and local maxima, strongest first, in cells of
// min_distance_px that no live track (or stronger corner) blocks with its neighbours; at most
// 2 max_new of them (some fail stereo) into scratch_.corners.
void StereoVo::corner_candidates(const cv::Mat& left, int max_new) {
  const StereoVoConfig& c = config_;
  Scratch& s = scratch_;
  {
    const ScopedLibraryCall call(probe_, LibraryCall::kCornerEigenvalues);
    cv::cornerMinEigenVal(left, s.eigenvalues, 5, 3);
  }
  {
    const ScopedLibraryCall call(probe_, LibraryCall::kDilate);
    cv::dilate(s.eigenvalues, s.dilated, cv::Mat());
  }
  const int border = c.klt_window_px / 2 + 1;
  const int cell = c.min_distance_px;
  const int gw = c.width_px / cell + 1, gh = c.height_px / cell + 1;
  s.occupied.assign(static_cast<std::size_t>(gw * gh), 0);
  const auto mark = [&](float x, float y) {
    const int gx = static_cast<int>(x) / cell, gy = static_cast<int>(y) / cell;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int X = gx + dx, Y = gy + dy;
        if (X >= 0 && Y >= 0 && X < gw && Y < gh) s.occupied[static_cast<std::size_t>(Y * gw + X)] = 1;
      }
  };
  for (const MapPoint& p : points_) mark(p.uv.x, p.uv.y);
  s.candidates.clear();
  const float thr = static_cast<float>(c.min_eigenvalue);
  for (int y = border; y < c.height_px - border; ++y) {
    const float* e = s.eigenvalues.ptr<float>(y);
    const float* d = s.dilated.ptr<float>(y);
    for (int x = border; x < c.width_px - border; ++x) {
      if (e[x] >= thr && e[x] >= d[x]) s.candidates.push_back({e[x], x, y});
    }
  }
  std::sort(s.candidates.begin(), s.candidates.end(), [](const Candidate& a, const Candidate& b) {
    return a.v != b.v ? a.v > b.v : (a.y != b.y ? a.y < b.y : a.x < b.x);
  });
  s.corners.clear();
  for (const Candidate& cd : s.candidates) {
    if (static_cast<int>(s.corners.size()) >= 2 * max_new) break;
    const std::size_t k = static_cast<std::size_t>((cd.y / cell) * gw + cd.x / cell);
    if (s.occupied[k]) continue;
    s.corners.emplace_back(static_cast<float>(cd.x), static_cast<float>(cd.y));
    mark(static_cast<float>(cd.x), static_cast<float>(cd.y));
  }
}

// Detects corners away from live tracks and triangulates them with the right image at the
// current pose; returns how many map points were added.
int StereoVo::add_points(const cv::Mat& left, const cv::Mat& right, int max_new) {
  if (max_new <= 0) return 0;
  const StereoVoConfig& c = config_;
  corner_candidates(left, max_new);
  const std::vector<cv::Point2f>& pl = scratch_.corners;
  if (pl.empty()) return 0;
  right_columns(left, right, pl, &scratch_.right_columns);
  const std::vector<float>& ur = scratch_.right_columns;
  const Eigen::Isometry3d T = pose_;
  int added = 0;
  for (std::size_t i = 0; i < pl.size() && added < max_new; ++i) {
    if (!std::isfinite(ur[i])) continue;
    const double z = c.fx * c.baseline_m / static_cast<double>(pl[i].x - ur[i]);
    const Eigen::Vector3d pc((pl[i].x - c.cx) * z / c.fx, (pl[i].y - c.cy) * z / c.fy, z);
    const Eigen::Vector3d pw = T * pc;
    const auto sigma = static_cast<float>(z * z * kDisparitySigmaPx / (c.fx * c.baseline_m));
    points_.push_back({next_id_++, pl[i], cv::Point3f(static_cast<float>(pw.x()), static_cast<float>(pw.y()),
                                                      static_cast<float>(pw.z())), true, ur[i], sigma});
    ++added;
  }
  return added;
}

// Tracks the map points previous -> current (starting where the prediction projects them, or
// at their previous pixel), then current -> previous from the forward results; appends the
// points that pass the forward-backward check to *kept.
void StereoVo::track(const std::vector<MapPoint>& points, const std::vector<cv::Mat>& from, const std::vector<cv::Mat>& to,
                     const Eigen::Isometry3d& predicted, std::vector<MapPoint>* kept, BackwardStart backward) {
  const StereoVoConfig& c = config_;
  Scratch& s = scratch_;
  if (points.empty()) return;
  const cv::Size win(c.klt_window_px, c.klt_window_px);
  s.p0.clear(), s.p1.clear();
  const Eigen::Isometry3d T_cw = predicted.inverse();
  for (const MapPoint& p : points) {
    s.p0.push_back(p.uv);
    cv::Point2f guess = p.uv;
    if (c.motion_prior) {
      const Eigen::Vector3d pc = T_cw * Eigen::Vector3d(p.world.x, p.world.y, p.world.z);
      if (pc.z() > c.min_depth_m) {
        const cv::Point2f q(static_cast<float>(c.fx * pc.x() / pc.z() + c.cx), static_cast<float>(c.fy * pc.y() / pc.z() + c.cy));
        if (inside(q, c.width_px, c.height_px, 0.0f)) guess = q;
      }
    }
    s.p1.push_back(guess);
  }
  const bool mirrored = backward == BackwardStart::kMirroredPrediction;
  if (mirrored) s.guesses = s.p1;
  {
    const ScopedLibraryCall call(probe_, LibraryCall::kOpticalFlow);
    cv::calcOpticalFlowPyrLK(from, to, s.p0, s.p1, s.st1, s.err, win, c.klt_levels, klt_termination(), cv::OPTFLOW_USE_INITIAL_FLOW);
  }
  if (mirrored) {
    s.pb.resize(s.p0.size());
    for (std::size_t i = 0; i < s.p0.size(); ++i) s.pb[i] = s.p0[i] + (s.p1[i] - s.guesses[i]);
  }
  {
    const ScopedLibraryCall call(probe_, LibraryCall::kOpticalFlow);
    cv::calcOpticalFlowPyrLK(to, from, s.p1, s.pb, s.st2, s.err, win, c.klt_levels, klt_termination(),
                             mirrored ? cv::OPTFLOW_USE_INITIAL_FLOW : 0);
  }
  for (std::size_t i = 0; i < s.p0.size(); ++i) {
    if (!s.st1[i] || !s.st2[i] || !inside(s.p1[i], c.width_px, c.height_px, 2.0f)) continue;
    if (cv::norm(s.pb[i] - s.p0[i]) > c.max_fb_error_px) continue;
    MapPoint m = points[i];
    m.uv = s.p1[i];
    ++m.seen;
    kept->push_back(m);
  }
}

// PnP RANSAC selects the inliers; Levenberg-Marquardt on them from `start` gives the pose. A
// map on one plane (a wall) has two PnP solutions that explain the pixels about equally, and
// RANSAC's minimal fits sometimes return the far one; LM from the start stays in its basin.
bool StereoVo::measure(const std::vector<MapPoint>& points, const Eigen::Isometry3d& start, Eigen::Isometry3d* T,
                       std::vector<int>* inliers, std::optional<PoseCovariance>* covariance) {
  const StereoVoConfig& c = config_;
  Scratch& s = scratch_;
  if (static_cast<int>(points.size()) < c.min_inliers) return false;
  s.world.clear(), s.pixels.clear();
  for (const MapPoint& p : points) s.world.push_back(p.world), s.pixels.push_back(p.uv);
  try {
    to_rvec_tvec(start);
    bool ok = false;
    {
      const ScopedLibraryCall call(probe_, LibraryCall::kPnpRansac);
      ok = cv::solvePnPRansac(s.world, s.pixels, s.K, cv::noArray(), s.rvec, s.tvec, false, c.ransac_iterations,
                              static_cast<float>(c.ransac_reprojection_px), 0.99, *inliers, cv::SOLVEPNP_AP3P);
    }
    if (!ok || static_cast<int>(inliers->size()) < c.min_inliers) return false;
    s.inlier_world.clear(), s.inlier_pixels.clear();
    for (int k : *inliers) {
      s.inlier_world.push_back(s.world[static_cast<std::size_t>(k)]);
      s.inlier_pixels.push_back(s.pixels[static_cast<std::size_t>(k)]);
    }
    to_rvec_tvec(start);
    {
      const ScopedLibraryCall call(probe_, LibraryCall::kPnpRefine);
      cv::solvePnPRefineLM(s.inlier_world, s.inlier_pixels, s.K, cv::noArray(), s.rvec, s.tvec);
    }
    if (!cv::checkRange(s.rvec) || !cv::checkRange(s.tvec)) return false;
    if (covariance) {
      // Into rows of the kept storage (OpenCV reallocates only if its Jacobian's width differs).
      cv::Mat J = s.jacobian.rowRange(0, std::min(s.jacobian.rows, 2 * static_cast<int>(s.inlier_world.size())));
      {
        const ScopedLibraryCall call(probe_, LibraryCall::kProjectPoints);
        cv::projectPoints(s.inlier_world, s.rvec, s.tvec, s.K, cv::noArray(), s.projected, J);
      }
      *covariance = pnp_pose_covariance_from_projection(s.projected, J, s.inlier_pixels, s.rvec, s.tvec, kMinPixelSigmaPx);
    }
    *T = from_rvec_tvec();
  } catch (const cv::Exception&) {
    return false;  // degenerate geometry: a failed measurement
  }
  return true;
}

// The measured frame keeps its PnP inliers only (in their order).
void StereoVo::keep_inliers(const std::vector<int>& inliers) {
  std::vector<MapPoint>& in = scratch_.tracked;
  in.clear();
  for (int k : inliers) in.push_back(points_[static_cast<std::size_t>(k)]);
  points_.swap(in);
}

// The inliers' reprojection errors at the measured pose go into their RMS.
void StereoVo::score_inliers(const Eigen::Isometry3d& T) {
  const Eigen::Isometry3d T_cw = T.inverse();
  for (MapPoint& p : points_) {
    const Eigen::Vector3d pc = T_cw * Eigen::Vector3d(p.world.x, p.world.y, p.world.z);
    if (!(pc.z() > 0)) continue;
    const double du = config_.fx * pc.x() / pc.z() + config_.cx - p.uv.x, dv = config_.fy * pc.y() / pc.z() + config_.cy - p.uv.y;
    p.sq_error_px2 += static_cast<float>(du * du + dv * dv);
    ++p.measured;
  }
}

}  // namespace apace

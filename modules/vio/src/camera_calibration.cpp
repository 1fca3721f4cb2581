// Strict loader of the stereo calibration file (see camera_calibration.hpp).
#include "apace/vio/camera_calibration.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>

#include <opencv2/core/persistence.hpp>

namespace apace {

namespace {
constexpr std::array<const char*, 9> kKeys = {
    "image_width", "image_height", "camera_matrix_left", "distortion_coefficients_left", "camera_matrix_right",
    "distortion_coefficients_right", "R", "T", "T_body_left"};

struct Reader {
  const cv::FileNode& root;
  const std::string& source;
  std::string error;

  bool fail(const std::string& key, const std::string& what) {
    if (error.empty()) error = source + ": " + key + ": " + what;
    return false;
  }
  bool integer(const char* key, int lo, int hi, int* out) {
    const cv::FileNode n = root[key];
    if (n.empty() || n.isNone()) return fail(key, "missing");
    if (!n.isInt()) return fail(key, "must be an integer");
    const int v = static_cast<int>(n);
    if (v < lo || v > hi) return fail(key, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    *out = v;
    return true;
  }
  // A rows x cols matrix of finite numbers (an !!opencv-matrix).
  bool matrix(const char* key, int rows, int cols, cv::Mat* out) {
    const cv::FileNode n = root[key];
    if (n.empty() || n.isNone()) return fail(key, "missing");
    cv::Mat m;
    try {
      if (!n.isMap()) return fail(key, "must be an !!opencv-matrix");
      n >> m;
    } catch (const cv::Exception& e) {
      return fail(key, std::string("not a matrix: ") + e.what());
    }
    if (m.empty()) return fail(key, "must be an !!opencv-matrix");
    if (m.rows != rows || m.cols != cols)
      return fail(key, "must be " + std::to_string(rows) + "x" + std::to_string(cols) + ", got " + std::to_string(m.rows) +
                           "x" + std::to_string(m.cols));
    m.convertTo(*out, CV_64F);
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c)
        if (!std::isfinite(out->at<double>(r, c))) return fail(key, "non-finite value");
    return true;
  }
};

template <int R, int C>
Eigen::Matrix<double, R, C> to_eigen(const cv::Mat& m) {
  Eigen::Matrix<double, R, C> e;
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) e(r, c) = m.at<double>(r, c);
  return e;
}

Result<StereoCalibration> read(cv::FileStorage& fs, const std::string& source) {
  const cv::FileNode root = fs.root();
  if (!root.isMap()) return make_error(ErrorCode::kParseError, source + ": not an OpenCV FileStorage map");
  for (const std::string& k : root.keys())
    if (std::find_if(kKeys.begin(), kKeys.end(), [&](const char* want) { return k == want; }) == kKeys.end())
      return make_error(ErrorCode::kParseError, source + ": " + k + ": unknown key");
  Reader rd{root, source, {}};
  StereoCalibration c;
  cv::Mat kl, kr, dl, dr, r, t, tb;
  const bool ok = rd.integer("image_width", 8, 8192, &c.width_px) && rd.integer("image_height", 8, 8192, &c.height_px) &&
                  rd.matrix("camera_matrix_left", 3, 3, &kl) && rd.matrix("distortion_coefficients_left", 1, 5, &dl) &&
                  rd.matrix("camera_matrix_right", 3, 3, &kr) &&
                  rd.matrix("distortion_coefficients_right", 1, 5, &dr) && rd.matrix("R", 3, 3, &r) &&
                  rd.matrix("T", 3, 1, &t) && rd.matrix("T_body_left", 4, 4, &tb);
  if (!ok) return make_error(ErrorCode::kParseError, rd.error);
  c.K_left = to_eigen<3, 3>(kl);
  c.K_right = to_eigen<3, 3>(kr);
  c.dist_left = to_eigen<1, 5>(dl).transpose();
  c.dist_right = to_eigen<1, 5>(dr).transpose();
  c.R = to_eigen<3, 3>(r);
  c.T = to_eigen<3, 1>(t);
  const Eigen::Matrix4d tb4 = to_eigen<4, 4>(tb);
  c.T_body_left.matrix() = tb4;

  auto bad = [&](const std::string& key, const std::string& what) {
    return make_error(ErrorCode::kInvalidArgument, source + ": " + key + ": " + what);
  };
  for (const auto& [key, K] : {std::pair<const char*, const Eigen::Matrix3d*>{"camera_matrix_left", &c.K_left},
                               {"camera_matrix_right", &c.K_right}}) {
    if (!((*K)(0, 0) > 0 && (*K)(1, 1) > 0) || (*K)(0, 1) != 0 || (*K)(1, 0) != 0 || (*K)(2, 0) != 0 ||
        (*K)(2, 1) != 0 || (*K)(2, 2) != 1)
      return bad(key, "must be [fx 0 cx; 0 fy cy; 0 0 1] with fx, fy > 0");
  }
  const double tol = 1e-9;
  if (!c.dist_left.isZero(0)) return bad("distortion_coefficients_left", "must be zero: the VO takes rectified, undistorted images");
  if (!c.dist_right.isZero(0)) return bad("distortion_coefficients_right", "must be zero: the VO takes rectified, undistorted images");
  if (!c.K_left.isApprox(c.K_right, tol)) return bad("camera_matrix_right", "must equal camera_matrix_left (rectified pair)");
  if (!(c.R - Eigen::Matrix3d::Identity()).isZero(tol)) return bad("R", "must be the identity (rectified pair)");
  if (!(c.T.x() < 0) || std::abs(c.T.y()) > tol || std::abs(c.T.z()) > tol)
    return bad("T", "must be (-baseline, 0, 0) with baseline > 0: the right camera along +x of the left (rectified pair)");
  const Eigen::Matrix3d rb = c.T_body_left.linear();
  if (!(rb.transpose() * rb - Eigen::Matrix3d::Identity()).isZero(1e-6) || std::abs(rb.determinant() - 1.0) > 1e-6 ||
      !tb4.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1)))
    return bad("T_body_left", "must be a rigid transform [R t; 0 0 0 1] with R a rotation");
  return c;
}

Result<StereoCalibration> open_and_read(const std::string& text_or_path, int flags, const std::string& source) {
  try {
    cv::FileStorage fs(text_or_path, flags);
    if (!fs.isOpened()) return make_error(ErrorCode::kIoError, source + ": cannot open the calibration file");
    return read(fs, source);
  } catch (const cv::Exception& e) {
    return make_error(ErrorCode::kParseError, source + ": " + e.what());
  }
}
}  // namespace

Eigen::Isometry3d StereoCalibration::T_body_right() const noexcept {
  Eigen::Isometry3d T_right_left = Eigen::Isometry3d::Identity();
  T_right_left.linear() = R;
  T_right_left.translation() = T;
  return T_body_left * T_right_left.inverse();
}

StereoVoConfig StereoCalibration::vo_config(const StereoVoConfig& base) const noexcept {
  StereoVoConfig v = base;
  v.width_px = width_px;
  v.height_px = height_px;
  v.fx = K_left(0, 0);
  v.fy = K_left(1, 1);
  v.cx = K_left(0, 2);
  v.cy = K_left(1, 2);
  v.baseline_m = baseline_m();
  return v;
}

Result<StereoCalibration> load_stereo_calibration(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))  // checked here: OpenCV would log its own line
    return make_error(ErrorCode::kIoError, path + ": cannot open the calibration file (no such file)");
  return open_and_read(path, cv::FileStorage::READ, path);
}

Result<StereoCalibration> parse_stereo_calibration(const std::string& text, const std::string& source_name) {
  return open_and_read(text, cv::FileStorage::READ | cv::FileStorage::MEMORY, source_name);
}

}  // namespace apace

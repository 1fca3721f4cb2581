// Strict loader of the stereo calibration file (see camera_calibration.hpp).
#include "apace/vio/camera_calibration.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>

#include <opencv2/core/persistence.hpp>

namespace apace {

namespace {
// Key names as written in the file: the project's own spelling and the short one of OpenCV's
// stereo calibration sample (K1 D1 K2 D2); either may be used, not both.
struct KeySpelling {
  const char* name;
  const char* alias;  // nullptr: none
};
constexpr std::array<KeySpelling, 10> kKeys = {{{"image_width", nullptr},
                                                {"image_height", nullptr},
                                                {"distortion_model", nullptr},
                                                {"camera_matrix_left", "K1"},
                                                {"distortion_coefficients_left", "D1"},
                                                {"camera_matrix_right", "K2"},
                                                {"distortion_coefficients_right", "D2"},
                                                {"R", nullptr},
                                                {"T", nullptr},
                                                {"T_body_left", nullptr}}};

constexpr double kMaxStereoRotation_rad = 30.0 * M_PI / 180.0;
constexpr double kMinBaseline_m = 1e-3, kMaxBaseline_m = 5.0;

struct Reader {
  const cv::FileNode& root;
  const std::string& source;
  std::string error;

  bool fail(const std::string& key, const std::string& what) {
    if (error.empty()) error = source + ": " + key + ": " + what;
    return false;
  }
  // The spelling of `key` the file uses (the name when neither is present); false when both are.
  bool spelling(const char* key, std::string* used) {
    for (const KeySpelling& k : kKeys) {
      if (std::string(k.name) != key) continue;
      const bool has_name = !root[k.name].empty(), has_alias = k.alias && !root[k.alias].empty();
      if (has_name && has_alias) return fail(k.name, std::string("given twice (also as ") + k.alias + ")");
      *used = has_alias ? k.alias : k.name;
      return true;
    }
    *used = key;
    return true;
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
  bool model(DistortionModel* out) {
    const cv::FileNode n = root["distortion_model"];
    if (n.empty() || n.isNone()) return true;  // optional: plumb_bob
    if (!n.isString()) return fail("distortion_model", "must be a string");
    const std::string s = n.string();
    if (s == "plumb_bob" || s == "radtan" || s == "rational_polynomial") *out = DistortionModel::kPlumbBob;
    else if (s == "equidistant" || s == "fisheye") *out = DistortionModel::kEquidistant;
    else return fail("distortion_model", "'" + s + "' is not plumb_bob, radtan, rational_polynomial or equidistant");
    return true;
  }
  // A matrix of finite numbers (an !!opencv-matrix) of any shape.
  bool any_matrix(const char* canonical, cv::Mat* out, std::string* key) {
    if (!spelling(canonical, key)) return false;
    const cv::FileNode n = root[*key];
    if (n.empty() || n.isNone()) return fail(*key, "missing");
    cv::Mat m;
    try {
      if (!n.isMap()) return fail(*key, "must be an !!opencv-matrix");
      n >> m;
    } catch (const cv::Exception& e) {
      return fail(*key, std::string("not a matrix: ") + e.what());
    }
    if (m.empty() || m.channels() != 1) return fail(*key, "must be an !!opencv-matrix");
    m.convertTo(*out, CV_64F);
    for (int r = 0; r < out->rows; ++r)
      for (int c = 0; c < out->cols; ++c)
        if (!std::isfinite(out->at<double>(r, c))) return fail(*key, "non-finite value");
    return true;
  }
  // A rows x cols matrix of finite numbers.
  bool matrix(const char* canonical, int rows, int cols, cv::Mat* out) {
    std::string key;
    if (!any_matrix(canonical, out, &key)) return false;
    if (out->rows != rows || out->cols != cols)
      return fail(key, "must be " + std::to_string(rows) + "x" + std::to_string(cols) + ", got " +
                           std::to_string(out->rows) + "x" + std::to_string(out->cols));
    return true;
  }
  // A 1xN or Nx1 coefficient vector with the model's N, zero-padded to 8.
  bool distortion(const char* canonical, DistortionModel model, StereoCalibration::Distortion* out) {
    std::string key;
    cv::Mat m;
    if (!any_matrix(canonical, &m, &key)) return false;
    const int n = m.rows * m.cols;
    const bool ok_shape = m.rows == 1 || m.cols == 1;
    if (model == DistortionModel::kEquidistant) {
      if (!ok_shape || n != 4) return fail(key, "must be 1x4 or 4x1 (k1 k2 k3 k4) for the equidistant model");
    } else if (!ok_shape || (n != 4 && n != 5 && n != 8)) {
      return fail(key, "must be 1xN or Nx1 with N = 4, 5 or 8 (k1 k2 p1 p2 [k3 [k4 k5 k6]]) for plumb_bob, got " +
                           std::to_string(m.rows) + "x" + std::to_string(m.cols));
    }
    out->setZero();
    for (int i = 0; i < n; ++i) (*out)[i] = m.at<double>(m.rows == 1 ? 0 : i, m.rows == 1 ? i : 0);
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

bool known_key(const std::string& k) {
  return std::any_of(kKeys.begin(), kKeys.end(),
                     [&](const KeySpelling& s) { return k == s.name || (s.alias && k == s.alias); });
}

Result<StereoCalibration> read(cv::FileStorage& fs, const std::string& source) {
  const cv::FileNode root = fs.root();
  if (!root.isMap()) return make_error(ErrorCode::kParseError, source + ": not an OpenCV FileStorage map");
  for (const std::string& k : root.keys())
    if (!known_key(k)) return make_error(ErrorCode::kParseError, source + ": " + k + ": unknown key");
  Reader rd{root, source, {}};
  StereoCalibration c;
  cv::Mat kl, kr, r, t, tb;
  std::string kl_key, kr_key;
  const bool ok = rd.integer("image_width", 8, 8192, &c.width_px) && rd.integer("image_height", 8, 8192, &c.height_px) &&
                  rd.model(&c.distortion_model) && rd.matrix("camera_matrix_left", 3, 3, &kl) &&
                  rd.distortion("distortion_coefficients_left", c.distortion_model, &c.dist_left) &&
                  rd.matrix("camera_matrix_right", 3, 3, &kr) &&
                  rd.distortion("distortion_coefficients_right", c.distortion_model, &c.dist_right) &&
                  rd.matrix("R", 3, 3, &r) && rd.matrix("T", 3, 1, &t) && rd.matrix("T_body_left", 4, 4, &tb) &&
                  rd.spelling("camera_matrix_left", &kl_key) && rd.spelling("camera_matrix_right", &kr_key);
  if (!ok) return make_error(ErrorCode::kParseError, rd.error);
  c.K_left = to_eigen<3, 3>(kl);
  c.K_right = to_eigen<3, 3>(kr);
  c.R = to_eigen<3, 3>(r);
  c.T = to_eigen<3, 1>(t);
  const Eigen::Matrix4d tb4 = to_eigen<4, 4>(tb);
  c.T_body_left.matrix() = tb4;

  auto bad = [&](const std::string& key, const std::string& what) {
    return make_error(ErrorCode::kInvalidArgument, source + ": " + key + ": " + what);
  };
  for (const auto& [key, K] : {std::pair<const std::string*, const Eigen::Matrix3d*>{&kl_key, &c.K_left},
                               {&kr_key, &c.K_right}}) {
    if (!((*K)(0, 0) > 0 && (*K)(1, 1) > 0) || (*K)(0, 1) != 0 || (*K)(1, 0) != 0 || (*K)(2, 0) != 0 ||
        (*K)(2, 1) != 0 || (*K)(2, 2) != 1)
      return bad(*key, "must be [fx 0 cx; 0 fy cy; 0 0 1] with fx, fy > 0");
    if (!((*K)(0, 2) >= 0 && (*K)(0, 2) <= c.width_px - 1 && (*K)(1, 2) >= 0 && (*K)(1, 2) <= c.height_px - 1))
      return bad(*key, "principal point (cx, cy) must be inside the image [0, width-1] x [0, height-1]");
  }
  const Eigen::Matrix3d& R = c.R;
  if (!(R.transpose() * R - Eigen::Matrix3d::Identity()).isZero(1e-6) || std::abs(R.determinant() - 1.0) > 1e-6)
    return bad("R", "must be a rotation matrix (orthonormal, determinant 1)");
  if (Eigen::AngleAxisd(R).angle() > kMaxStereoRotation_rad)
    return bad("R", "rotation between the cameras must be below 30 deg");
  const double b = c.T.norm();
  if (!(b >= kMinBaseline_m && b <= kMaxBaseline_m)) return bad("T", "baseline |T| must be in [0.001, 5] m");
  if (!(c.T.x() < 0) || std::abs(c.T.x()) < std::abs(c.T.y()) || std::abs(c.T.x()) < std::abs(c.T.z()))
    return bad("T", "the right camera must lie mainly along +x of the left (T.x < 0 and |T.x| the largest component)");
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

bool StereoCalibration::rectified() const noexcept {
  constexpr double tol = 1e-9;
  return distortion_model == DistortionModel::kPlumbBob && dist_left.isZero(0) && dist_right.isZero(0) &&
         K_left.isApprox(K_right, tol) && (R - Eigen::Matrix3d::Identity()).isZero(tol) && T.x() < 0 &&
         std::abs(T.y()) <= tol && std::abs(T.z()) <= tol;
}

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

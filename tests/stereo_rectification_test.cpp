// modules/vio raw-camera support: the calibration loader's raw-rig keys and its errors, and
// StereoRectifier. Synthetic raw pairs: Gaussian blobs at the projections (cv::projectPoints
// through the raw K, D, R, T) of known 3D points; after rectification the blobs of a point
// lie on the same row in both images, at the ideal pinhole projection of the rectified
// cameras, and triangulate (rectified intrinsics, baseline, folded extrinsic) to the point's
// true position in the body frame. The already rectified shipped rig takes the identity path.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>

#include "apace/vio/camera_calibration.hpp"
#include "apace/vio/stereo_rectification.hpp"
#include "support/alloc_counter.hpp"

namespace apace {
namespace {

const std::string kShipped = std::string(APACE_SOURCE_DIR) + "/config/camera_calibration.yaml";
const std::string kRawExample = std::string(APACE_SOURCE_DIR) + "/config/camera_calibration_raw_example.yaml";

std::string read_text(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// The raw example's text with one edit, parsed.
Result<StereoCalibration> parse_edited(const std::string& from, const std::string& to) {
  std::string text = read_text(kRawExample);
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return parse_stereo_calibration(text, "raw.yaml");
}

void expect_error(const Result<StereoCalibration>& r, const std::string& what) {
  ASSERT_FALSE(r) << "accepted, expected an error with: " << what;
  EXPECT_NE(r.error().message.find(what), std::string::npos) << r.error().message;
}

Eigen::Matrix3d rotation(double rx, double ry, double rz) {
  const Eigen::Vector3d v(rx, ry, rz);
  return Eigen::AngleAxisd(v.norm(), v.normalized()).toRotationMatrix();
}

// A wide-baseline raw plumb_bob rig built in code (8 coefficients), and a fisheye rig.
StereoCalibration plumb_bob_rig() {
  StereoCalibration c;
  c.width_px = 640, c.height_px = 480;
  c.K_left << 415.0, 0, 318.2, 0, 413.5, 245.6, 0, 0, 1;
  c.K_right << 419.4, 0, 324.9, 0, 418.1, 236.3, 0, 0, 1;
  c.dist_left << -0.25, 0.07, 0.0011, -0.0007, -0.009, 0.002, -0.001, 0.0005;
  c.dist_right << -0.24, 0.065, -0.0009, 0.0006, -0.008, 0.0015, -0.0008, 0.0004;
  c.R = rotation(0.015, -0.025, 0.008);
  c.T = Eigen::Vector3d(-0.12, 0.002, -0.0015);
  c.T_body_left.matrix() << 0, 0, 1, 0.10, -1, 0, 0, 0.06, 0, -1, 0, 0, 0, 0, 0, 1;
  return c;
}
StereoCalibration fisheye_rig() {
  StereoCalibration c = plumb_bob_rig();
  c.distortion_model = DistortionModel::kEquidistant;
  c.K_left << 285.0, 0, 321.0, 0, 284.2, 241.5, 0, 0, 1;
  c.K_right << 287.3, 0, 317.4, 0, 286.9, 238.8, 0, 0, 1;
  c.dist_left.setZero(), c.dist_right.setZero();
  c.dist_left.head<4>() << -0.012, 0.021, -0.006, 0.0011;
  c.dist_right.head<4>() << -0.010, 0.018, -0.005, 0.0009;
  return c;
}

cv::Mat cv_mat(const Eigen::Matrix3d& m) {
  cv::Mat c(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) c.at<double>(r, k) = m(r, k);
  return c;
}

// Raw pixel of a point given in the raw camera's frame.
cv::Point2d project_raw(const StereoCalibration& cal, bool left, const Eigen::Vector3d& X) {
  const std::vector<cv::Point3d> obj{{X.x(), X.y(), X.z()}};
  std::vector<cv::Point2d> img;
  const cv::Mat K = cv_mat(left ? cal.K_left : cal.K_right);
  const StereoCalibration::Distortion& d = left ? cal.dist_left : cal.dist_right;
  const cv::Mat zero = cv::Mat::zeros(3, 1, CV_64F);
  if (cal.distortion_model == DistortionModel::kEquidistant) {
    const cv::Mat D = (cv::Mat_<double>(1, 4) << d[0], d[1], d[2], d[3]);
    cv::fisheye::projectPoints(obj, img, zero, zero, K, D);
  } else {
    cv::Mat D(1, 8, CV_64F);
    for (int i = 0; i < 8; ++i) D.at<double>(0, i) = d[i];
    cv::projectPoints(obj, zero, zero, K, D, img);
  }
  return img[0];
}

void draw_blob(cv::Mat& img, cv::Point2d c, double sigma_px, double amplitude) {
  const int r = static_cast<int>(std::ceil(4 * sigma_px));
  for (int y = static_cast<int>(c.y) - r; y <= static_cast<int>(c.y) + r + 1; ++y)
    for (int x = static_cast<int>(c.x) - r; x <= static_cast<int>(c.x) + r + 1; ++x) {
      if (x < 0 || y < 0 || x >= img.cols || y >= img.rows) continue;
      const double d2 = (x - c.x) * (x - c.x) + (y - c.y) * (y - c.y);
      img.at<float>(y, x) += static_cast<float>(amplitude * std::exp(-d2 / (2 * sigma_px * sigma_px)));
    }
}

// Intensity-weighted centroid above the background around `guess`.
cv::Point2d centroid(const cv::Mat& img, cv::Point2d guess, int radius, double background) {
  double sw = 0, sx = 0, sy = 0;
  const int gx = static_cast<int>(std::lround(guess.x)), gy = static_cast<int>(std::lround(guess.y));
  for (int y = gy - radius; y <= gy + radius; ++y)
    for (int x = gx - radius; x <= gx + radius; ++x) {
      if (x < 0 || y < 0 || x >= img.cols || y >= img.rows) continue;
      const double w = std::max(0.0, img.at<std::uint8_t>(y, x) - background);
      sw += w, sx += w * x, sy += w * y;
    }
  return sw > 0 ? cv::Point2d(sx / sw, sy / sw) : cv::Point2d(-1e9, -1e9);
}

struct Truth {
  Eigen::Vector3d X_raw_left;  // in the raw left camera
  cv::Point2d ideal_left, ideal_right;  // ideal pinhole projections in the rectified pair
};

struct RectifiedErrors {
  int points = 0;
  double max_row_diff_px = 0;    // |v_left - v_right|, measured
  double max_pinhole_err_px = 0; // measured vs ideal rectified pinhole projection
  double max_rel_body_err = 0;   // |triangulated - true| / depth, in the body frame
  double max_rel_body_err_unfolded = 0;  // the same with the raw T_body_left (no folding)
};

// Renders the blobs of points spread over the rectified view into a raw pair, rectifies it and
// measures the blobs.
RectifiedErrors measure(const StereoCalibration& cal, const StereoRectifier& rect) {
  const double bg = 20, amp = 200, sigma = 1.3;
  cv::Mat raw_l(cal.height_px, cal.width_px, CV_32F, cv::Scalar(bg)), raw_r = raw_l.clone();
  std::vector<Truth> pts;
  int i = 0;
  for (double v = 45; v < cal.height_px - 40; v += 48)
    for (double u = 45; u < cal.width_px - 40; u += 56, ++i) {
      const double z = 1.5 + 0.4 * (i % 5);
      const Eigen::Vector3d X_rect(z * (u - rect.cx()) / rect.fx(), z * (v - rect.cy()) / rect.fy(), z);
      Truth t;
      t.X_raw_left = rect.R_rect_left().transpose() * X_rect;
      const Eigen::Vector3d X_raw_right = cal.R * t.X_raw_left + cal.T;
      const Eigen::Vector3d X_rect_right = rect.R_rect_right() * X_raw_right;
      t.ideal_left = {u, v};
      t.ideal_right = {rect.fx() * X_rect_right.x() / X_rect_right.z() + rect.cx(),
                       rect.fy() * X_rect_right.y() / X_rect_right.z() + rect.cy()};
      const cv::Point2d pl = project_raw(cal, true, t.X_raw_left), pr = project_raw(cal, false, X_raw_right);
      const auto inside = [&](cv::Point2d p, double m) {
        return p.x > m && p.y > m && p.x < cal.width_px - 1 - m && p.y < cal.height_px - 1 - m;
      };
      if (!inside(pl, 8) || !inside(pr, 8) || !inside(t.ideal_right, 10)) continue;
      draw_blob(raw_l, pl, sigma, amp);
      draw_blob(raw_r, pr, sigma, amp);
      pts.push_back(t);
    }
  cv::Mat l8, r8, out_l, out_r;
  raw_l.convertTo(l8, CV_8U);
  raw_r.convertTo(r8, CV_8U);
  EXPECT_TRUE(rect.rectify(l8, r8, out_l, out_r));
  RectifiedErrors e;
  for (const Truth& t : pts) {
    const cv::Point2d ml = centroid(out_l, t.ideal_left, 7, bg), mr = centroid(out_r, t.ideal_right, 7, bg);
    e.max_row_diff_px = std::max(e.max_row_diff_px, std::abs(ml.y - mr.y));
    e.max_pinhole_err_px = std::max({e.max_pinhole_err_px, std::hypot(ml.x - t.ideal_left.x, ml.y - t.ideal_left.y),
                                     std::hypot(mr.x - t.ideal_right.x, mr.y - t.ideal_right.y)});
    const double disparity = ml.x - mr.x;
    const double z = rect.fx() * rect.baseline_m() / disparity;
    const Eigen::Vector3d X_rect(z * (ml.x - rect.cx()) / rect.fx(), z * (ml.y - rect.cy()) / rect.fy(), z);
    const Eigen::Vector3d truth_body = cal.T_body_left * t.X_raw_left;
    e.max_rel_body_err = std::max(e.max_rel_body_err, (rect.T_body_left() * X_rect - truth_body).norm() / z);
    e.max_rel_body_err_unfolded =
        std::max(e.max_rel_body_err_unfolded, (cal.T_body_left * X_rect - truth_body).norm() / z);
    ++e.points;
  }
  return e;
}

TEST(StereoRectifier, RawPlumbBobPairEndsOnTheSameRowAtThePinholeProjection) {
  const StereoCalibration cal = plumb_bob_rig();
  ASSERT_FALSE(cal.rectified());
  auto rect = StereoRectifier::create(cal);
  ASSERT_TRUE(rect) << rect.error().message;
  EXPECT_FALSE(rect->identity());
  EXPECT_EQ(rect->map_left_xy().type(), CV_16SC2);
  EXPECT_EQ(rect->map_left_frac().type(), CV_16UC1);
  const RectifiedErrors e = measure(cal, *rect);
  EXPECT_GT(e.points, 60);
  EXPECT_LT(e.max_row_diff_px, 0.5);
  EXPECT_LT(e.max_pinhole_err_px, 0.25);
  EXPECT_LT(e.max_rel_body_err, 0.01);
  // The check has the power to see a missing fold of the rectifying rotation.
  EXPECT_GT(e.max_rel_body_err_unfolded, 3 * e.max_rel_body_err);
  RecordProperty("max_row_diff_px", std::to_string(e.max_row_diff_px));
  RecordProperty("max_pinhole_err_px", std::to_string(e.max_pinhole_err_px));
  std::printf("plumb_bob: %d points, max |dv| %.3f px, max pinhole error %.3f px, max body error %.4f of depth "
              "(unfolded %.4f)\n",
              e.points, e.max_row_diff_px, e.max_pinhole_err_px, e.max_rel_body_err, e.max_rel_body_err_unfolded);
}

TEST(StereoRectifier, RawFisheyePairEndsOnTheSameRowAtThePinholeProjection) {
  const StereoCalibration cal = fisheye_rig();
  auto rect = StereoRectifier::create(cal);
  ASSERT_TRUE(rect) << rect.error().message;
  EXPECT_FALSE(rect->identity());
  const RectifiedErrors e = measure(cal, *rect);
  EXPECT_GT(e.points, 60);
  EXPECT_LT(e.max_row_diff_px, 0.5);
  EXPECT_LT(e.max_pinhole_err_px, 0.25);
  EXPECT_LT(e.max_rel_body_err, 0.01);
  EXPECT_GT(e.max_rel_body_err_unfolded, 3 * e.max_rel_body_err);
  std::printf("equidistant: %d points, max |dv| %.3f px, max pinhole error %.3f px, max body error %.4f of depth\n",
              e.points, e.max_row_diff_px, e.max_pinhole_err_px, e.max_rel_body_err);
}

TEST(StereoRectifier, ShippedRawExampleRectifies) {
  auto cal = load_stereo_calibration(kRawExample);
  ASSERT_TRUE(cal) << cal.error().message;
  EXPECT_FALSE(cal->rectified());
  auto rect = StereoRectifier::create(*cal);
  ASSERT_TRUE(rect) << rect.error().message;
  const RectifiedErrors e = measure(*cal, *rect);
  EXPECT_GT(e.points, 60);
  EXPECT_LT(e.max_row_diff_px, 0.5);
  EXPECT_LT(e.max_pinhole_err_px, 0.25);
  EXPECT_LT(e.max_rel_body_err, 0.02);  // 60 mm baseline: half the disparity of the 120 mm rig
}

// The rectified rig, exactly: the baseline is the camera centres' distance, both rectified
// cameras share the orientation, the right one sits at the raw right camera's centre, and a
// point's ideal rectified projections triangulate to its body position.
TEST(StereoRectifier, RectifiedRigAndFoldedExtrinsic) {
  for (const StereoCalibration& cal : {plumb_bob_rig(), fisheye_rig()}) {
    auto rect = StereoRectifier::create(cal);
    ASSERT_TRUE(rect) << rect.error().message;
    EXPECT_NEAR(rect->baseline_m(), cal.T.norm(), 1e-9);
    EXPECT_DOUBLE_EQ(rect->fx(), rect->fy());
    const Eigen::Matrix3d Rl = rect->R_rect_left(), Rr = rect->R_rect_right();
    EXPECT_TRUE((Rl.transpose() * Rl).isIdentity(1e-9));
    // Same orientation: R_rect_right R = R_rect_left (X_rect_right = X_rect_left - (b, 0, 0)).
    EXPECT_TRUE((Rr * cal.R).isApprox(Rl, 1e-9)) << Rr * cal.R << "\n" << Rl;
    EXPECT_TRUE((rect->T_body_right().translation() - cal.T_body_right().translation()).isZero(1e-9));
    EXPECT_TRUE(rect->T_body_right().linear().isApprox(cal.T_body_right().linear() * Rr.transpose(), 1e-9));
    EXPECT_TRUE(rect->T_body_left().linear().isApprox(cal.T_body_left.linear() * Rl.transpose(), 1e-12));
    EXPECT_TRUE(rect->T_body_left().translation().isApprox(cal.T_body_left.translation(), 1e-12));

    const Eigen::Vector3d p_body(3.0, 0.4, -0.3);  // 3 m ahead, a little left and below
    const Eigen::Vector3d X_left = cal.T_body_left.inverse() * p_body;
    const Eigen::Vector3d Xl = Rl * X_left, Xr = Rr * (cal.R * X_left + cal.T);
    const double ul = rect->fx() * Xl.x() / Xl.z() + rect->cx(), vl = rect->fy() * Xl.y() / Xl.z() + rect->cy();
    const double ur = rect->fx() * Xr.x() / Xr.z() + rect->cx(), vr = rect->fy() * Xr.y() / Xr.z() + rect->cy();
    EXPECT_NEAR(vl, vr, 1e-9);
    const double z = rect->fx() * rect->baseline_m() / (ul - ur);
    const Eigen::Vector3d X(z * (ul - rect->cx()) / rect->fx(), z * (vl - rect->cy()) / rect->fy(), z);
    EXPECT_TRUE((rect->T_body_left() * X - p_body).isZero(1e-9)) << (rect->T_body_left() * X).transpose();

    const StereoVoConfig vo = rect->vo_config();
    EXPECT_EQ(vo.fx, rect->fx());
    EXPECT_EQ(vo.cy, rect->cy());
    EXPECT_EQ(vo.baseline_m, rect->baseline_m());
  }
}

TEST(StereoRectifier, AlreadyRectifiedRigTakesTheIdentityPath) {
  auto cal = load_stereo_calibration(kShipped);
  ASSERT_TRUE(cal) << cal.error().message;
  EXPECT_TRUE(cal->rectified());
  auto rect = StereoRectifier::create(*cal);
  ASSERT_TRUE(rect) << rect.error().message;
  EXPECT_TRUE(rect->identity());
  EXPECT_TRUE(rect->map_left_xy().empty());
  EXPECT_TRUE(rect->map_right_xy().empty());
  // Exactly the calibration's numbers (bit-identical VO configuration and extrinsic).
  const StereoVoConfig a = cal->vo_config(), b = rect->vo_config();
  EXPECT_EQ(a.fx, b.fx);
  EXPECT_EQ(a.fy, b.fy);
  EXPECT_EQ(a.cx, b.cx);
  EXPECT_EQ(a.cy, b.cy);
  EXPECT_EQ(a.baseline_m, b.baseline_m);
  EXPECT_EQ(rect->T_body_left().matrix(), cal->T_body_left.matrix());
  EXPECT_EQ(rect->R_rect_left(), Eigen::Matrix3d::Identity());
  // rectify() on the identity path is a plain copy.
  cv::Mat l(480, 640, CV_8UC1), r(480, 640, CV_8UC1), ol, orr;
  cv::randu(l, 0, 255);
  cv::randu(r, 0, 255);
  ASSERT_TRUE(rect->rectify(l, r, ol, orr));
  EXPECT_EQ(cv::norm(l, ol, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(r, orr, cv::NORM_INF), 0.0);

  // A rotation of a hundredth of a degree is no longer rectified: it gets maps.
  StereoCalibration tilted = *cal;
  tilted.R = rotation(0.0, 0.0002, 0.0);
  EXPECT_FALSE(tilted.rectified());
  auto rt = StereoRectifier::create(tilted);
  ASSERT_TRUE(rt) << rt.error().message;
  EXPECT_FALSE(rt->identity());
}

// cv::remap goes through OpenCV's parallel_for_ (TBB here), which allocates a few small task
// objects per call; what must not happen is a per-pair image buffer: the outputs keep their
// memory and the count stays at that small bound (measured: 19 per pair with 2 threads).
TEST(StereoRectifier, RemapReusesItsBuffers) {
  auto cal = load_stereo_calibration(kRawExample);
  ASSERT_TRUE(cal);
  auto rect = StereoRectifier::create(*cal);
  ASSERT_TRUE(rect);
  cv::Mat l(480, 640, CV_8UC1), r(480, 640, CV_8UC1), ol, orr;
  cv::randu(l, 0, 255);
  cv::randu(r, 0, 255);
  ASSERT_TRUE(rect->rectify(l, r, ol, orr));  // allocates the outputs once
  const std::uint8_t *pl = ol.data, *pr = orr.data;
  testing::AllocationCounter counter;
  constexpr int kPairs = 20;
  for (int i = 0; i < kPairs; ++i) ASSERT_TRUE(rect->rectify(l, r, ol, orr));
  const std::size_t n = counter.count();
  EXPECT_EQ(ol.data, pl);
  EXPECT_EQ(orr.data, pr);
  EXPECT_LE(n, 40u * kPairs) << "allocations per pair: " << static_cast<double>(n) / kPairs;
  std::printf("cv::remap pair: %.1f allocations per pair on this thread (OpenCV %d threads)\n",
              static_cast<double>(n) / kPairs, cv::getNumThreads());
  // The identity path and a preallocated buffer pair: a copy, no allocation at all.
  auto id = StereoRectifier::create(*load_stereo_calibration(kShipped));
  ASSERT_TRUE(id);
  ASSERT_TRUE(id->rectify(l, r, ol, orr));
  testing::AllocationCounter copy_counter;
  ASSERT_TRUE(id->rectify(l, r, ol, orr));
  EXPECT_EQ(copy_counter.count(), 0u);
}

TEST(StereoRectifier, RejectsBadInputAndBadCalibrations) {
  auto rect = StereoRectifier::create(plumb_bob_rig());
  ASSERT_TRUE(rect);
  cv::Mat small(240, 320, CV_8UC1, cv::Scalar(0)), ok(480, 640, CV_8UC1, cv::Scalar(0)), colour(480, 640, CV_8UC3), o1, o2;
  EXPECT_FALSE(rect->rectify(small, ok, o1, o2));
  EXPECT_FALSE(rect->rectify(colour, ok, o1, o2));
  cv::Mat alias = ok;
  EXPECT_FALSE(rect->rectify(ok, ok.clone(), alias, o2));
  // Distortion that blows the image up (k1 = 50: a rectified focal length ~150 times the raw).
  StereoCalibration folded = plumb_bob_rig();
  folded.dist_left << 50.0, 0, 0, 0, 0, 0, 0, 0;
  auto f = StereoRectifier::create(folded);
  ASSERT_FALSE(f);
  EXPECT_NE(f.error().message.find("rectification: the rectified focal length"), std::string::npos) << f.error().message;
  RectifierOptions bad_alpha;
  bad_alpha.alpha = 1.5;
  EXPECT_FALSE(StereoRectifier::create(plumb_bob_rig(), bad_alpha));
}

TEST(CameraCalibrationRaw, AcceptsRawRigsAndTheirSpellings) {
  auto raw = load_stereo_calibration(kRawExample);
  ASSERT_TRUE(raw) << raw.error().message;
  EXPECT_EQ(raw->distortion_model, DistortionModel::kPlumbBob);
  EXPECT_DOUBLE_EQ(raw->dist_left[0], -0.281);
  EXPECT_DOUBLE_EQ(raw->dist_left[4], -0.0121);
  EXPECT_EQ(raw->dist_left[5], 0.0);  // zero-padded
  EXPECT_NEAR(raw->baseline_m(), 0.06, 1e-4);

  // 4 and 8 coefficients, as a column; OpenCV's sample names K1 D1 K2 D2; radtan.
  auto four = parse_edited("  rows: 1\n  cols: 5\n  dt: d\n  data: [ -0.281, 0.0893, 0.00081, -0.00052, -0.0121 ]",
                           "  rows: 4\n  cols: 1\n  dt: d\n  data: [ -0.281, 0.0893, 0.00081, -0.00052 ]");
  ASSERT_TRUE(four) << four.error().message;
  EXPECT_EQ(four->dist_left[4], 0.0);
  EXPECT_DOUBLE_EQ(four->dist_left[3], -0.00052);
  auto eight = parse_edited("data: [ -0.281, 0.0893, 0.00081, -0.00052, -0.0121 ]",
                            "data: [ -0.281, 0.0893, 0.00081, -0.00052, -0.0121, 0.01, 0.002, 0.0003 ]");
  EXPECT_FALSE(eight);  // 8 numbers in a 1x5 matrix: OpenCV's own error
  std::string text = read_text(kRawExample);
  for (auto [from, to] : {std::pair{"camera_matrix_left:", "K1:"}, std::pair{"distortion_coefficients_left:", "D1:"},
                          std::pair{"camera_matrix_right:", "K2:"}, std::pair{"distortion_coefficients_right:", "D2:"},
                          std::pair{"distortion_model: plumb_bob", "distortion_model: radtan"}})
    text.replace(text.find(from), std::string(from).size(), to);
  auto aliases = parse_stereo_calibration(text, "aliases.yaml");
  ASSERT_TRUE(aliases) << aliases.error().message;
  EXPECT_EQ(aliases->K_left, raw->K_left);
  EXPECT_EQ(aliases->dist_right, raw->dist_right);
  // distortion_model is optional (plumb_bob).
  auto no_model = parse_edited("distortion_model: plumb_bob\n", "");
  ASSERT_TRUE(no_model) << no_model.error().message;
  EXPECT_EQ(no_model->distortion_model, DistortionModel::kPlumbBob);
}

TEST(CameraCalibrationRaw, ErrorsNameTheKey) {
  expect_error(parse_edited("distortion_model: plumb_bob", "distortion_model: kannala"),
               "raw.yaml: distortion_model: 'kannala' is not");
  expect_error(parse_edited("distortion_model: plumb_bob", "distortion_model: equidistant"),
               "distortion_coefficients_left: must be 1x4 or 4x1");
  expect_error(parse_edited("  rows: 1\n  cols: 5\n  dt: d\n  data: [ -0.281, 0.0893, 0.00081, -0.00052, -0.0121 ]",
                            "  rows: 1\n  cols: 3\n  dt: d\n  data: [ -0.281, 0.0893, 0.00081 ]"),
               "distortion_coefficients_left: must be 1xN or Nx1 with N = 4, 5 or 8");
  expect_error(parse_edited("  rows: 1\n  cols: 5\n  dt: d\n  data: [ -0.274",
                            "  rows: 5\n  cols: 5\n  dt: d\n  data: [ -0.274"),
               "distortion_coefficients_right");
  expect_error(parse_edited("-0.281, 0.0893", ".nan, 0.0893"), "distortion_coefficients_left: non-finite value");
  expect_error(parse_edited("data: [ 421.3, 0., 322.4,", "data: [ 421.3, 0., 922.4,"),
               "camera_matrix_left: principal point");
  expect_error(parse_edited("data: [ 424.0, 0., 316.9,", "data: [ -424.0, 0., 316.9,"),
               "camera_matrix_right: must be [fx 0 cx; 0 fy cy; 0 0 1]");
  expect_error(parse_edited("0.9998015089, -0.0061134539", "1.9998015089, -0.0061134539"), "R: must be a rotation");
  expect_error(parse_edited("data: [ -0.0600, 0.0009, -0.0004 ]", "data: [ 0.0600, 0.0009, -0.0004 ]"),
               "T: the right camera must lie mainly along +x");
  expect_error(parse_edited("data: [ -0.0600, 0.0009, -0.0004 ]", "data: [ -0.0600, 0.09, -0.0004 ]"),
               "T: the right camera must lie mainly along +x");
  expect_error(parse_edited("data: [ -0.0600, 0.0009, -0.0004 ]", "data: [ -0.0002, 0.0001, 0.0 ]"),
               "T: baseline |T| must be in");
  expect_error(parse_edited("distortion_model: plumb_bob\n", "distortion_model: plumb_bob\nD1: !!opencv-matrix\n  rows: 1\n  cols: 4\n  dt: d\n  data: [ 0., 0., 0., 0. ]\n"),
               "distortion_coefficients_left: given twice (also as D1)");
  expect_error(parse_edited("distortion_model: plumb_bob\n", "distortion_model: plumb_bob\nP1: 1\n"), "P1: unknown key");
  // A 45 deg rotation between the cameras (about y).
  expect_error(parse_edited("0.9998015089, -0.0061134539, -0.0189622885,\n          0.0058854642, 0.9999100041, -0.0120559155,\n          0.0190342853, 0.0119419206, 0.9997475114",
                            "0.7071067812, 0., 0.7071067812,\n          0., 1., 0.,\n          -0.7071067812, 0., 0.7071067812"),
               "R: rotation between the cameras must be below 30 deg");
}

}  // namespace
}  // namespace apace

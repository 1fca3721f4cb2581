// apace-vio's visual-odometry glue: the shipped stereo calibration is the renderer's rig and
// loads strictly; the directory frame source reads its layout and rejects bad files; the V4L2
// source names a missing device; VisualOdometrySource on rendered pairs tracks the true pose
// in the map frame from the known start pose and publishes finite features.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <opencv2/core/persistence.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "apace/hil/renderer.hpp"
#include "apace/rt/visual_odometry_source.hpp"
#include "apace/scenario/scenario.hpp"
#include "apace/vio/camera_calibration.hpp"
#include "support/emulated_v4l2_device.hpp"
#include "support/raw_stereo.hpp"

namespace apace::rt {
namespace {

const std::string kCalibration = std::string(APACE_SOURCE_DIR) + "/config/camera_calibration.yaml";

std::string read_text(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::filesystem::path fresh_dir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / (name + "_" + std::to_string(getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

TEST(CameraCalibration, ShippedFileIsTheRenderersRig) {
  auto cal = load_stereo_calibration(kCalibration);
  ASSERT_TRUE(cal) << cal.error().message;
  auto scenario = load_scenario(std::string(APACE_SOURCE_DIR) + "/scenarios/paper_room.yaml");
  ASSERT_TRUE(scenario) << scenario.error().message;
  const PinholeCamera cam = PinholeCamera::from_spec(scenario->camera);
  EXPECT_EQ(cal->width_px, cam.width_px);
  EXPECT_EQ(cal->height_px, cam.height_px);
  EXPECT_NEAR(cal->K_left(0, 0), cam.fx, 1e-9);
  EXPECT_NEAR(cal->K_left(1, 1), cam.fy, 1e-9);
  EXPECT_NEAR(cal->K_left(0, 2), cam.cx, 1e-12);
  EXPECT_NEAR(cal->K_left(1, 2), cam.cy, 1e-12);
  const StereoRig rig;
  EXPECT_NEAR(cal->baseline_m(), rig.baseline_m, 1e-12);
  EXPECT_TRUE(cal->T_body_left.matrix().isApprox(rig.T_body_left().matrix(), 1e-12)) << cal->T_body_left.matrix();
  EXPECT_TRUE(cal->T_body_right().matrix().isApprox(rig.T_body_right().matrix(), 1e-12)) << cal->T_body_right().matrix();
  EXPECT_TRUE(cal->rectified());  // no remap for the simulator's rig
  const StereoVoConfig vo = cal->vo_config();
  EXPECT_NEAR(vo.fx, cam.fx, 1e-9);
  EXPECT_NEAR(vo.baseline_m, rig.baseline_m, 1e-12);
}

TEST(CameraCalibration, OpenCvReadsTheShippedFile) {
  cv::FileStorage fs(kCalibration, cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  cv::Mat k;
  fs["camera_matrix_left"] >> k;
  ASSERT_EQ(k.rows, 3);
  EXPECT_NEAR(k.at<double>(0, 0), 343.1579872078984, 1e-9);
  EXPECT_EQ(static_cast<int>(fs["image_width"]), 640);
}

// The shipped text with one edit, parsed.
Result<StereoCalibration> parse_edited(const std::string& from, const std::string& to) {
  std::string text = read_text(kCalibration);
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return parse_stereo_calibration(text, "edited.yaml");
}

TEST(CameraCalibration, StrictKeysAndShapes) {
  auto missing = parse_edited("image_height: 480\n", "");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("edited.yaml: image_height: missing"), std::string::npos) << missing.error().message;

  auto unknown = parse_edited("image_height: 480\n", "image_height: 480\nimage_heigth: 480\n");
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.error().message.find("image_heigth: unknown key"), std::string::npos) << unknown.error().message;

  auto shape = parse_edited("  rows: 3\n  cols: 1\n", "  rows: 1\n  cols: 3\n");
  ASSERT_FALSE(shape);
  EXPECT_NE(shape.error().message.find("T: must be 3x1"), std::string::npos) << shape.error().message;

  // Distortion is a raw rig now (rectified at start-up), no longer an error.
  auto distorted = parse_edited("data: [ 0., 0., 0., 0., 0. ]", "data: [ 0.1, 0., 0., 0., 0. ]");
  ASSERT_TRUE(distorted) << distorted.error().message;
  EXPECT_FALSE(distorted->rectified());
  auto short_dist = parse_edited("data: [ 0., 0., 0., 0., 0. ]", "data: [ 0., 0. ]");
  ASSERT_FALSE(short_dist);
  EXPECT_NE(short_dist.error().message.find("distortion_coefficients_left"), std::string::npos);

  auto not_rigid = parse_edited("data: [ 0., 0., 1., 0.10,", "data: [ 0., 0., 2., 0.10,");
  ASSERT_FALSE(not_rigid);
  EXPECT_NE(not_rigid.error().message.find("T_body_left"), std::string::npos);

  auto absent = load_stereo_calibration("/nonexistent/calibration.yaml");
  ASSERT_FALSE(absent);
  EXPECT_NE(absent.error().message.find("/nonexistent/calibration.yaml"), std::string::npos);
}

TEST(FrameSources, V4l2NamesTheMissingDevice) {
  auto src = make_v4l2_source("/dev/video-apace-none", 640, 480);
  ASSERT_FALSE(src);
  EXPECT_NE(src.error().message.find("v4l2: cannot open camera /dev/video-apace-none"), std::string::npos)
      << src.error().message;
}

TEST(FrameSources, DirectoryRejectsBadTimestamps) {
  const auto d = fresh_dir("apace_vio_dir_bad");
  std::filesystem::create_directories(d / "left");
  std::filesystem::create_directories(d / "right");
  EXPECT_FALSE(make_directory_source(d.string(), 640, 480));  // no timestamps.txt
  std::ofstream(d / "timestamps.txt") << "# frame time\n000000 0.0\n000001 0.0\n";
  auto dup = make_directory_source(d.string(), 640, 480);
  ASSERT_FALSE(dup);
  EXPECT_NE(dup.error().message.find("timestamps.txt:3: time must increase strictly"), std::string::npos)
      << dup.error().message;
  std::ofstream(d / "timestamps.txt") << "12 0.0\n";
  auto name = make_directory_source(d.string(), 640, 480);
  ASSERT_FALSE(name);
  EXPECT_NE(name.error().message.find("not six digits"), std::string::npos);
  // A listed frame without its image: an error when it is due, naming the file.
  std::ofstream(d / "timestamps.txt") << "000000 0.5\n";
  auto missing = make_directory_source(d.string(), 640, 480);
  ASSERT_TRUE(missing) << missing.error().message;
  StereoFrame f;
  auto r = (*missing)->next(1'000'000'000, f);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("left/000000.png"), std::string::npos) << r.error().message;
  std::filesystem::remove_all(d);
}

Result<Scenario> textured_room() {
  return parse_scenario(R"(version: 1
name: textured_room
world: {min_m: [-4.0, -3.0, 0.0], max_m: [4.0, 3.0, 3.0], resolution_m: 0.1, walls_texture: rich}
obstacles:
  - {name: box, center_m: [1.5, 0.8, 0.75], size_m: [0.8, 0.8, 1.5], yaw_rad: 0.0, texture: rich}
features: {density_per_m2: 5.0, seed: 1}
start: {position_m: [-2.0, 0.0, 1.3], yaw_rad: 0.2}
goal: {position_m: [1.0, 0.0, 1.3]}
limits: {v_max_mps: 1.0, a_max_mps2: 1.0, yaw_rate_max_radps: 1.0}
camera: {hfov_deg: 86.0, vfov_deg: 57.0, width_px: 640, height_px: 480, rate_hz: 20.0, depth_m: 5.0}
)", "textured_room", "");
}

// Renders a short flight (forward along x at 0.5 m/s, 20 Hz) into the directory layout and
// replays it through VisualOdometrySource with explicit times (no wall clock involved).
TEST(VisualOdometrySource, DirectoryReplayTracksTheTruth) {
  auto scenario = textured_room();
  ASSERT_TRUE(scenario) << scenario.error().message;
  auto cal = load_stereo_calibration(kCalibration);
  ASSERT_TRUE(cal) << cal.error().message;
  auto renderer = Renderer::create(*scenario, PinholeCamera::from_spec(scenario->camera), RenderConfig{});
  ASSERT_TRUE(renderer) << renderer.error().message;

  const auto d = fresh_dir("apace_vio_dir");
  std::filesystem::create_directories(d / "left");
  std::filesystem::create_directories(d / "right");
  std::ofstream ts(d / "timestamps.txt");
  ts << "# frame time_s\n";
  constexpr int kFrames = 30;
  constexpr double kDt = 0.05;
  std::vector<Eigen::Isometry3d> truth;
  Rng noise(3);
  for (int i = 0; i < kFrames; ++i) {
    Eigen::Isometry3d T_wb = Eigen::Isometry3d::Identity();
    T_wb.linear() = Eigen::AngleAxisd(0.2 + 0.005 * i, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T_wb.translation() = scenario->start_position_m + Eigen::Vector3d(0.5 * kDt * i, 0.0, 0.0);
    truth.push_back(T_wb);
    cv::Mat left, right;
    ASSERT_TRUE(renderer->render(T_wb * cal->T_body_left, &noise, &left, nullptr));
    ASSERT_TRUE(renderer->render(T_wb * cal->T_body_right(), &noise, &right, nullptr));
    char name[16];
    std::snprintf(name, sizeof name, "%06d", i);
    ASSERT_TRUE(cv::imwrite((d / "left" / (std::string(name) + ".png")).string(), left));
    ASSERT_TRUE(cv::imwrite((d / "right" / (std::string(name) + ".png")).string(), right));
    ts << name << " " << 10.0 + kDt * i << "\n";
  }
  ts.close();

  auto frames = make_directory_source(d.string(), cal->width_px, cal->height_px);
  ASSERT_TRUE(frames) << frames.error().message;
  Eigen::Isometry3d start = Eigen::Isometry3d::Identity();
  start.linear() = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  start.translation() = scenario->start_position_m;
  auto vo = VisualOdometrySource::create(std::move(*frames), *cal, start);
  ASSERT_TRUE(vo) << vo.error().message;

  const std::uint64_t t0 = 5'000'000'000ull;
  msg::Odometry odom{};
  auto features = std::make_unique<msg::Features>();
  auto landmarks = std::make_unique<msg::Landmarks>();
  int published = 0, tracking = 0, landmark_sets = 0;
  double max_err = 0.0;
  // Polled at 100 Hz of explicit time: a frame is due every 5th poll.
  for (int k = 0; k < kFrames * 5 + 5; ++k) {
    const std::uint64_t now = t0 + static_cast<std::uint64_t>(k) * 10'000'000ull;
    if (!(*vo)->estimate(now, odom)) continue;
    ASSERT_EQ(check(odom), Rejection::kNone);
    EXPECT_EQ(odom.source, static_cast<std::uint8_t>(msg::OdometrySource::kVisualOdometry));
    EXPECT_EQ(odom.header.stamp_ns, t0 + static_cast<std::uint64_t>(std::llround(published * kDt * 1e9)));
    const Eigen::Vector3d p(odom.position_m[0], odom.position_m[1], odom.position_m[2]);
    max_err = std::max(max_err, (p - truth[static_cast<std::size_t>(published)].translation()).norm());
    if (odom.estimator_state == static_cast<std::uint8_t>(msg::EstimatorState::kTracking)) {
      ++tracking;
      EXPECT_EQ(odom.reset_counter, 1u);  // the map initialized once
      const Eigen::Map<const Eigen::Matrix<double, 6, 6, Eigen::RowMajor>> P(odom.pose_covariance);
      EXPECT_GT(P.diagonal().minCoeff(), 0.0);
      EXPECT_LT(std::sqrt(P.topLeftCorner<3, 3>().trace()), 0.2);  // an estimated, not the unknown, covariance
      EXPECT_GT(odom.velocity_covariance[0], 0.0);
    }
    if (const std::uint16_t n = (*vo)->landmark_batches(); n > 0) {
      ++landmark_sets;
      (*vo)->landmarks(static_cast<std::uint64_t>(landmark_sets), static_cast<std::uint32_t>(landmark_sets), 0, *landmarks);
      EXPECT_EQ(check(*landmarks), Rejection::kNone);
      EXPECT_GT(landmarks->count, 30u);
      EXPECT_EQ(landmarks->batches, n);
    }
    (*vo)->features(static_cast<std::uint64_t>(published + 1), *features);
    EXPECT_EQ(check(*features), Rejection::kNone);
    EXPECT_GT(features->count, 30u);
    ++published;
  }
  ASSERT_EQ((*vo)->error(), nullptr) << (*vo)->error()->message;
  EXPECT_TRUE((*vo)->finished());
  EXPECT_EQ(published, kFrames);
  EXPECT_EQ(tracking, kFrames - 1);  // the first pair builds the map (initializing)
  EXPECT_GE(landmark_sets, 2);        // the first map, then keyframes
  EXPECT_LT(max_err, 0.05) << "VO position error against the rendered truth";
  // The last estimate moved with the vehicle (0.5 m/s) in the map frame.
  EXPECT_NEAR(odom.velocity_mps[0], 0.5, 0.15);
  std::filesystem::remove_all(d);
}

// A raw rig through the same path: the renderer's pinhole images resampled into distorted
// images of tilted cameras with their own intrinsics (plumb_bob), a raw calibration file
// written for them, and the directory replay through VisualOdometrySource, which rectifies.
// The body pose must come out right: the rectifying rotation is folded into the extrinsic
// (without the fold the VO's motion, anchored at the start pose, would be turned by it).
TEST(VisualOdometrySource, RawDistortedRigIsRectifiedAndTracksTheTruth) {
  auto scenario = textured_room();
  ASSERT_TRUE(scenario) << scenario.error().message;
  const PinholeCamera render_cam = PinholeCamera::from_spec(scenario->camera);
  auto renderer = Renderer::create(*scenario, render_cam, RenderConfig{});
  ASSERT_TRUE(renderer) << renderer.error().message;
  auto shipped = load_stereo_calibration(kCalibration);
  ASSERT_TRUE(shipped);

  // The raw rig: the left camera tilted by ~1.5 deg in the body, the right one rotated ~2 deg
  // against it, both with barrel distortion and their own camera matrices.
  StereoCalibration raw;
  raw.width_px = 640, raw.height_px = 480;
  raw.K_left << 500.0, 0, 322.0, 0, 498.5, 241.0, 0, 0, 1;
  raw.K_right << 503.0, 0, 317.5, 0, 501.0, 238.5, 0, 0, 1;
  raw.dist_left << -0.08, 0.01, 0.0004, -0.0003, 0, 0, 0, 0;
  raw.dist_right << -0.075, 0.009, -0.0003, 0.0002, 0, 0, 0, 0;
  const Eigen::Vector3d rv(0.012, -0.028, 0.01);
  raw.R = Eigen::AngleAxisd(rv.norm(), rv.normalized()).toRotationMatrix();
  raw.T = Eigen::Vector3d(-0.05, 0.0006, 0.0004);
  raw.T_body_left = shipped->T_body_left;
  raw.T_body_left.linear() = raw.T_body_left.linear() * Eigen::AngleAxisd(0.026, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();

  const auto d = fresh_dir("apace_vio_raw_dir");
  {
    cv::FileStorage fs((d / "calibration.yaml").string(), cv::FileStorage::WRITE);
    auto m3 = [](const Eigen::Matrix3d& e) {
      cv::Mat c(3, 3, CV_64F);
      for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 3; ++k) c.at<double>(r, k) = e(r, k);
      return c;
    };
    cv::Mat dl(1, 4, CV_64F), dr(1, 4, CV_64F), t(3, 1, CV_64F), tb(4, 4, CV_64F);
    for (int i = 0; i < 4; ++i) dl.at<double>(0, i) = raw.dist_left[i], dr.at<double>(0, i) = raw.dist_right[i];
    for (int i = 0; i < 3; ++i) t.at<double>(i, 0) = raw.T[i];
    for (int r = 0; r < 4; ++r)
      for (int k = 0; k < 4; ++k) tb.at<double>(r, k) = raw.T_body_left.matrix()(r, k);
    fs << "image_width" << 640 << "image_height" << 480 << "distortion_model" << "plumb_bob"
       << "camera_matrix_left" << m3(raw.K_left) << "distortion_coefficients_left" << dl << "camera_matrix_right"
       << m3(raw.K_right) << "distortion_coefficients_right" << dr << "R" << m3(raw.R) << "T" << t << "T_body_left" << tb;
  }
  auto cal = load_stereo_calibration((d / "calibration.yaml").string());
  ASSERT_TRUE(cal) << cal.error().message;
  ASSERT_FALSE(cal->rectified());

  // Raw pixel -> pixel of the pinhole render of the same camera pose (the inverse distortion).
  const cv::Mat map_l = apace::testing::raw_from_render_map(raw.K_left, raw.dist_left, 640, 480, render_cam);
  const cv::Mat map_r = apace::testing::raw_from_render_map(raw.K_right, raw.dist_right, 640, 480, render_cam);

  std::filesystem::create_directories(d / "left");
  std::filesystem::create_directories(d / "right");
  std::ofstream ts(d / "timestamps.txt");
  constexpr int kFrames = 30;
  constexpr double kDt = 0.05;
  std::vector<Eigen::Isometry3d> truth;
  Rng noise(5);
  for (int i = 0; i < kFrames; ++i) {
    Eigen::Isometry3d T_wb = Eigen::Isometry3d::Identity();
    T_wb.linear() = Eigen::AngleAxisd(0.2 + 0.005 * i, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    // forward, left and up: a wrong camera rotation in the extrinsic rotates this displacement
    T_wb.translation() = scenario->start_position_m + Eigen::Vector3d(0.5, 0.3, 0.15) * (kDt * i);
    truth.push_back(T_wb);
    cv::Mat left, right, raw_l, raw_r;
    ASSERT_TRUE(renderer->render(T_wb * raw.T_body_left, &noise, &left, nullptr));
    ASSERT_TRUE(renderer->render(T_wb * raw.T_body_right(), &noise, &right, nullptr));
    cv::remap(left, raw_l, map_l, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
    cv::remap(right, raw_r, map_r, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
    char name[16];
    std::snprintf(name, sizeof name, "%06d", i);
    ASSERT_TRUE(cv::imwrite((d / "left" / (std::string(name) + ".png")).string(), raw_l));
    ASSERT_TRUE(cv::imwrite((d / "right" / (std::string(name) + ".png")).string(), raw_r));
    ts << name << " " << kDt * i << "\n";
  }
  ts.close();

  auto frames = make_directory_source(d.string(), cal->width_px, cal->height_px);
  ASSERT_TRUE(frames) << frames.error().message;
  auto vo = VisualOdometrySource::create(std::move(*frames), *cal, truth.front());
  ASSERT_TRUE(vo) << vo.error().message;
  ASSERT_FALSE((*vo)->rectifier().identity());
  const double fold_deg = Eigen::AngleAxisd((*vo)->rectifier().R_rect_left()).angle() * 180.0 / M_PI;
  msg::Odometry odom{};
  auto features = std::make_unique<msg::Features>();
  int published = 0, tracking = 0;
  double max_err = 0.0, max_att_deg = 0.0;
  Eigen::Vector3d first_p = Eigen::Vector3d::Zero(), last_p = Eigen::Vector3d::Zero();
  for (int k = 0; k < kFrames * 5 + 5; ++k) {
    const std::uint64_t now = 1'000'000'000ull + static_cast<std::uint64_t>(k) * 10'000'000ull;
    if (!(*vo)->estimate(now, odom)) continue;
    ASSERT_EQ(check(odom), Rejection::kNone);
    const Eigen::Isometry3d& T = truth[static_cast<std::size_t>(published)];
    const Eigen::Vector3d p(odom.position_m[0], odom.position_m[1], odom.position_m[2]);
    const Eigen::Quaterniond q(odom.orientation_xyzw[3], odom.orientation_xyzw[0], odom.orientation_xyzw[1],
                               odom.orientation_xyzw[2]);
    max_err = std::max(max_err, (p - T.translation()).norm());
    if (published == 0) first_p = p;
    last_p = p;
    max_att_deg = std::max(max_att_deg, Eigen::AngleAxisd(q.toRotationMatrix().transpose() * T.linear()).angle() * 180.0 / M_PI);
    if (odom.estimator_state == static_cast<std::uint8_t>(msg::EstimatorState::kTracking)) ++tracking;
    (*vo)->features(static_cast<std::uint64_t>(published + 1), *features);
    EXPECT_EQ(check(*features), Rejection::kNone);
    EXPECT_GT(features->count, 30u);
    ++published;
  }
  ASSERT_EQ((*vo)->error(), nullptr) << (*vo)->error()->message;
  EXPECT_EQ(published, kFrames);
  EXPECT_EQ(tracking, kFrames - 1);
  // Direction of the travelled displacement: a missing fold of the rectifying rotation turns
  // it by (the part perpendicular to it of) that rotation.
  const Eigen::Vector3d true_d = truth.back().translation() - truth.front().translation(), est_d = last_p - first_p;
  const double dir_deg = std::acos(std::clamp(true_d.normalized().dot(est_d.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
  std::printf("raw rig: rectifying rotation %.2f deg, max position error %.3f m, max attitude error %.2f deg, "
              "displacement direction error %.2f deg\n",
              fold_deg, max_err, max_att_deg, dir_deg);
  EXPECT_LT(max_err, 0.05) << "VO position error against the rendered truth";
  EXPECT_GT(fold_deg, 0.5);
  EXPECT_LT(max_att_deg, 0.6);
  // Measured: 0.33 deg; 2.1 deg with the fold left out of the extrinsic.
  EXPECT_LT(dir_deg, 0.8) << "displacement direction error (is the rectifying rotation folded into T_body_left?)";
  std::filesystem::remove_all(d);
}

// Pairs out of order or repeated (two publishers, a replayed log) are skipped and counted,
// never handed to the estimator (which needs strictly increasing time).
class ScriptedSource final : public StereoFrameSource {
 public:
  ScriptedSource(cv::Mat l, cv::Mat r, std::vector<std::uint64_t> stamps)
      : l_(std::move(l)), r_(std::move(r)), stamps_(std::move(stamps)) {}
  Result<bool> next(std::uint64_t, StereoFrame& out) override {
    if (i_ >= stamps_.size()) return false;
    out.left = l_.clone(), out.right = r_.clone(), out.stamp_ns = stamps_[i_++];
    return true;
  }
  bool finished() const noexcept override { return i_ >= stamps_.size(); }

 private:
  cv::Mat l_, r_;
  std::vector<std::uint64_t> stamps_;
  std::size_t i_ = 0;
};

// A rendered pair of a small richly textured room, from its start pose.
struct RenderedPair {
  StereoCalibration cal;
  Eigen::Isometry3d T_wb = Eigen::Isometry3d::Identity();
  cv::Mat left, right;
};
RenderedPair render_textured_box() {
  RenderedPair p;
  auto scenario = parse_scenario(R"(version: 1
name: textured_box
world: {min_m: [-3.0, -3.0, 0.0], max_m: [3.0, 3.0, 3.0], resolution_m: 0.1, walls_texture: rich}
obstacles: []
features: {density_per_m2: 5.0, seed: 1}
start: {position_m: [-1.0, 0.0, 1.3], yaw_rad: 0.0}
goal: {position_m: [1.0, 0.0, 1.3]}
limits: {v_max_mps: 1.0, a_max_mps2: 1.0, yaw_rate_max_radps: 1.0}
camera: {hfov_deg: 86.0, vfov_deg: 57.0, width_px: 640, height_px: 480, rate_hz: 20.0, depth_m: 5.0}
)", "textured_box", "");
  EXPECT_TRUE(scenario) << scenario.error().message;
  auto cal = load_stereo_calibration(kCalibration);
  EXPECT_TRUE(cal);
  if (!scenario || !cal) return p;
  p.cal = *cal;
  auto renderer = Renderer::create(*scenario, PinholeCamera::from_spec(scenario->camera), RenderConfig{});
  EXPECT_TRUE(renderer);
  if (!renderer) return p;
  p.T_wb.translation() = scenario->start_position_m;
  EXPECT_TRUE(renderer->render(p.T_wb * cal->T_body_left, nullptr, &p.left, nullptr));
  EXPECT_TRUE(renderer->render(p.T_wb * cal->T_body_right(), nullptr, &p.right, nullptr));
  return p;
}

TEST(VisualOdometrySource, SkipsPairsThatAreNotNewer) {
  const RenderedPair p = render_textured_box();
  ASSERT_FALSE(p.left.empty());
  const auto& cal = p.cal;
  const auto& T_wb = p.T_wb;
  const auto& left = p.left;
  const auto& right = p.right;
  const std::uint64_t s = 1'000'000'000ull;
  auto vo = VisualOdometrySource::create(std::make_unique<ScriptedSource>(left, right, std::vector<std::uint64_t>{
                                                                              2 * s, 2 * s, s, 3 * s}),
                                         cal, T_wb);
  ASSERT_TRUE(vo) << vo.error().message;
  msg::Odometry odom{};
  int published = 0;
  for (int k = 0; k < 4; ++k) published += (*vo)->estimate(0, odom) ? 1 : 0;
  ASSERT_EQ((*vo)->error(), nullptr) << (*vo)->error()->message;
  EXPECT_EQ(published, 2);
  EXPECT_EQ((*vo)->rejected_frames(), 2u);
  EXPECT_EQ(odom.header.stamp_ns, 3 * s);
  EXPECT_EQ(odom.estimator_state, static_cast<std::uint8_t>(msg::EstimatorState::kTracking));
  EXPECT_NEAR(odom.position_m[0], -1.0, 1e-3);
}

// IMU samples from before the first pair are dropped; one from the future (a bad clock) or with
// a NaN is refused and counted, so the true samples after it are still taken.
TEST(VisualOdometrySource, RefusesImuSamplesFromTheFutureOrWithANan) {
  const RenderedPair p = render_textured_box();
  ASSERT_FALSE(p.left.empty());
  const std::uint64_t s = 1'000'000'000ull;
  auto vo = VisualOdometrySource::create(
      std::make_unique<ScriptedSource>(p.left, p.right, std::vector<std::uint64_t>{2 * s}), p.cal, p.T_wb);
  ASSERT_TRUE(vo) << vo.error().message;
  const double w[3] = {0.0, 0.0, 0.1}, a[3] = {0.0, 0.0, 9.81}, nan_a[3] = {0.0, std::nan(""), 9.81};
  (*vo)->add_imu(s, a, w, s);
  EXPECT_EQ((*vo)->gyro_samples() + (*vo)->gyro_rejected(), 0u);
  msg::Odometry odom{};
  ASSERT_TRUE((*vo)->estimate(2 * s, odom));
  (*vo)->add_imu(12 * s, a, w, 2 * s + s / 100);
  EXPECT_EQ((*vo)->gyro_rejected(), 1u);
  (*vo)->add_imu(2 * s + s / 200, nan_a, w, 2 * s + s / 100);
  EXPECT_EQ((*vo)->gyro_rejected(), 2u);
  (*vo)->add_imu(2 * s + s / 100, a, w, 2 * s + s / 100);
  (*vo)->add_imu(2 * s + s / 50, a, w, 2 * s + s / 50);
  EXPECT_EQ((*vo)->gyro_samples(), 2u);
  EXPECT_EQ((*vo)->gyro_rejected(), 2u);
}

// A camera that goes away mid-flight (ENODEV through the V4L2 seam): the estimator publishes
// its last estimate flagged lost, with a growing position variance and no tracks, and takes the
// camera back when it returns.
TEST(VisualOdometrySource, SaysLostWhileTheCameraIsGone) {
  const RenderedPair p = render_textured_box();
  ASSERT_FALSE(p.left.empty());
  test::EmulatedV4l2Device dev(2 * 640, 480, V4L2_PIX_FMT_GREY);
  auto push = [&](std::uint64_t stamp_ns) {
    test::EmulatedV4l2Device::Frame f;
    cv::Mat sbs;
    cv::hconcat(p.left, p.right, sbs);
    f.bytes.assign(sbs.data, sbs.data + sbs.total());
    f.stamp_ns = stamp_ns;
    dev.push(std::move(f));
  };
  auto frames = make_v4l2_source("/dev/video-emulated", 640, 480, dev, 0.5);
  ASSERT_TRUE(frames) << frames.error().message;
  auto vo = VisualOdometrySource::create(std::move(*frames), p.cal, p.T_wb);
  ASSERT_TRUE(vo) << vo.error().message;
  VisualOdometrySource& src = **vo;
  const std::uint64_t ms = 1'000'000ull;
  msg::Odometry odom{};
  msg::Features feats{};
  push(1000 * ms), push(1050 * ms);
  ASSERT_TRUE(src.estimate(1000 * ms, odom));
  ASSERT_TRUE(src.estimate(1050 * ms, odom));
  EXPECT_EQ(odom.estimator_state, static_cast<std::uint8_t>(msg::EstimatorState::kTracking));
  const double tracked_var = odom.pose_covariance[0];
  dev.unplug();
  double last_var = tracked_var;
  for (std::uint64_t t = 1100; t <= 1300; t += 50) {
    ASSERT_TRUE(src.estimate(t * ms, odom)) << "t " << t << " ms";
    EXPECT_EQ(check(odom), Rejection::kNone);
    EXPECT_EQ(odom.estimator_state, static_cast<std::uint8_t>(msg::EstimatorState::kLost));
    EXPECT_EQ(odom.header.stamp_ns, t * ms);
    EXPECT_NEAR(odom.position_m[0], -1.0, 1e-3);
    EXPECT_EQ(odom.velocity_mps[0], 0.0);
    EXPECT_GT(odom.pose_covariance[0], last_var);
    last_var = odom.pose_covariance[0];
    src.features(1, feats);
    EXPECT_EQ(feats.count, 0u);
    EXPECT_EQ(src.landmark_batches(), 0);
  }
  EXPECT_EQ(src.error(), nullptr);
  EXPECT_TRUE(src.frame_source().device_lost());
  dev.plug();
  push(1700 * ms);
  ASSERT_TRUE(src.estimate(1700 * ms, odom));
  EXPECT_FALSE(src.frame_source().device_lost());
  EXPECT_EQ(src.frame_source().device_counters().reopens, 1u);
  EXPECT_EQ(odom.header.stamp_ns, 1700 * ms);
  EXPECT_NE(odom.estimator_state, static_cast<std::uint8_t>(msg::EstimatorState::kLost));
  EXPECT_NEAR(odom.position_m[0], -1.0, 1e-2);
  src.features(2, feats);
  EXPECT_GT(feats.count, 20u);
}

}  // namespace
}  // namespace apace::rt

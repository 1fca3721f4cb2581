// Integration (label integration): the hardware-in-the-loop chain through real processes on
// loopback UDP: apace-sim (vehicle + rendered stereo camera) -> rt/apace/camera/frames ->
// apace-vio (vio.source camera_topic: StereoVo) -> odometry -> apace-planner -> apace-setpoint
// -> rt/apace/setpoint -> apace-sim. A goal from apace-goal; checked: the odometry is visual
// odometry and tracking, stays within kMaxErrorM of the simulator's ground truth (matched by
// image stamp) for the whole flight window, and the setpoints and the true vehicle move
// towards the goal, with bad IMU batches (NaN, out of range, wrong version, stale, from the
// future) sent beside the simulator's and refused. Textured room (rich walls) so tracking never depends on luck; 15 Hz
// camera to keep the CPU use modest (two renders + one VO step per frame); 0.6 m/s so the
// motion between the pairs the VO gets stays small when a loaded machine makes it skip some.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "apace/hil/renderer.hpp"
#include "apace/scenario/scenario.hpp"
#include "hil_test_world.hpp"
#include "rt_observer.hpp"
#include "support/raw_stereo.hpp"

namespace apace::rt::testing {
namespace {

constexpr double kMaxErrorM = 0.25;  // VO vs ground truth, any frame of the flight window
constexpr double kFlightWindowS = 6.0;
// Cross builds run every process under qemu-user (APACE_TEST_EMULATOR).
const bool kEmulated = !std::string(APACE_TEST_EMULATOR).empty();

// Bad Imu_ batches on rt/apace/imu beside the simulator's good ones, by kind in turn: NaN
// rates, rates beyond any gyro's range, a wrong version (refused by the receiver check), and
// samples a second old or ten seconds ahead (valid messages the estimator refuses).
class BadImuSender {
 public:
  static constexpr std::uint32_t kSamples = 4;
  explicit BadImuSender(std::uint32_t domain) {
    auto p = Participant::create({domain, udp_config()});
    if (!p) {
      ADD_FAILURE() << p.error().message;
      return;
    }
    p_ = std::move(*p);
    topic_ = must(Topic<msg::Imu>::create(p_));
    writer_ = must(Writer<msg::Imu>::create(p_, topic_));
  }
  void send() {
    const int kind = sent_++ % 5;
    msg::Imu m{};
    const std::uint64_t now = monotonic_ns();
    const std::uint64_t t0 = kind == 3 ? now - 1'000'000'000ull : kind == 4 ? now + 10'000'000'000ull : now;
    m.count = kSamples;
    for (std::uint32_t i = 0; i < kSamples; ++i) {
      m.samples[i].stamp_ns = t0 + 2'000'000ull * i;
      m.samples[i].linear_acceleration_mps2[2] = 9.81;
      m.samples[i].angular_velocity_radps[2] = kind == 0 ? std::nan("") : kind == 1 ? 100.0 : 0.5;
    }
    stamp(m.header, msg::kFrameBodyFlu, static_cast<std::uint64_t>(sent_), m.samples[kSamples - 1].stamp_ns);
    if (kind == 2) m.header.version = static_cast<std::uint16_t>(msg::kVersion + 1);
    if (kind >= 3) estimator_refusable_ += kSamples;
    EXPECT_TRUE(writer_.write(m));
  }
  int sent() const { return sent_; }
  std::uint64_t estimator_refusable() const { return estimator_refusable_; }

 private:
  Participant p_;
  Topic<msg::Imu> topic_;
  Writer<msg::Imu> writer_;
  int sent_ = 0;
  std::uint64_t estimator_refusable_ = 0;
};

// The value of "key": in a process's stop line (-1 when absent).
long long stop_line_count(const std::string& log, const std::string& key) {
  const auto at = log.rfind("\"" + key + "\":");
  if (at == std::string::npos) return -1;
  return std::atoll(log.c_str() + at + key.size() + 3);
}

double distance_to(const double p[3], double x, double y, double z) {
  return std::sqrt((p[0] - x) * (p[0] - x) + (p[1] - y) * (p[1] - y) + (p[2] - z) * (p[2] - z));
}

TEST(HilLoop, SimVioPlannerSetpointClosesTheLoop) {
  ProcessHarness h;
  const std::uint32_t domain = test_domain(21);
  // Odometry is stamped with the image time: render + transport + VO under a loaded CI
  // machine can take longer than the harness's 0.3 s before the setpoint loop sees it.
  const std::string cfg_path = write_hil_config(
      h, domain, "sim:\n  disturbance_sigma_mps2: 0.1\nvio:\n  source: camera_topic\n  rate_hz: 200\n", "0.8");

  FlightWatcher w(domain);
  ASSERT_TRUE(w.ok());
  const std::vector<std::string> args{"--config", cfg_path, "--duration", "60"};
  const pid_t sim = h.start("apace-sim", args);
  const pid_t vio = h.start("apace-vio", args);
  const pid_t planner = h.start("apace-planner", args);
  const pid_t setpoint = h.start("apace-setpoint", args);

  // VO tracking from the frames of the simulator before any goal.
  const auto tracking = [](const msg::Odometry& o) {
    return o.estimator_state == static_cast<std::uint8_t>(msg::EstimatorState::kTracking);
  };
  ASSERT_TRUE(w.wait_for([&] { return !w.odom.empty() && tracking(w.odom.back()) && !w.setpoints.empty(); }, scaled(20.0)))
      << w.odom.size() << " odometry samples, " << w.truth.size() << " ground truth\n" << h.all_logs();
  const double start_to_goal = distance_to(w.setpoints.back().position_m, 2.0, 0.0, 1.3);
  const double true_start_to_goal = distance_to(w.truth.rbegin()->second.position_m, 2.0, 0.0, 1.3);

  const pid_t g = h.start("apace-goal", {"--config", cfg_path, "--goal", "2.0,0.0,1.3", "--id", "7", "--wait", "10"});
  ASSERT_TRUE(w.wait_for([&] { return !h.running(g); }, scaled(15.0))) << h.all_logs();
  ASSERT_EQ(h.stop(g), 0) << h.all_logs();

  const std::size_t odom_from = w.odom.size(), sp_from = w.setpoints.size(), truth_from = w.truth.size();
  BadImuSender bad_imu(domain);
  for (int i = 0; i < static_cast<int>(kFlightWindowS / 0.05); ++i) {
    bad_imu.send();
    w.wait_for([] { return false; }, 0.05);
  }
  // Half the 15 Hz camera as estimates; a sanitizer build's VO runs slower (ASan -O1: 6 Hz
  // measured at load 1-2), so there the rate asked is divided by the time scale and the
  // estimates' quality is still judged below.
  const std::size_t needed = odom_from + static_cast<std::size_t>(kFlightWindowS * 15 * 0.5 / kTimeScale);
  if (kEmulated && w.odom.size() <= needed) {
    // Under qemu-user every instruction is translated: measured 1.5-2.3 Hz of rendered pairs
    // and as many VO estimates (apace-sim's two renders per pair are the bottleneck; load 2-4)
    // from the 15 Hz loop, too slow for the loop to be judged.
    GTEST_SKIP() << "emulated: VO at " << static_cast<double>(w.odom.size() - odom_from) / kFlightWindowS
                 << " Hz, ground truth (rendered pairs) at "
                 << static_cast<double>(w.truth.size() - truth_from) / kFlightWindowS
                 << " Hz; the closed loop needs >= 7.5 Hz of its 15 Hz camera (runs on the host and the target)";
  }
  ASSERT_GT(w.odom.size(), needed) << "VO published too few estimates\n" << h.all_logs();

  int compared = 0, lost = 0;
  double max_err = 0.0;
  for (std::size_t i = odom_from; i < w.odom.size(); ++i) {
    const msg::Odometry& o = w.odom[i];
    ASSERT_EQ(check(o), Rejection::kNone);
    EXPECT_EQ(o.source, static_cast<std::uint8_t>(msg::OdometrySource::kVisualOdometry));
    if (!tracking(o)) ++lost;
    const auto it = w.truth.find(o.header.stamp_ns);
    if (it == w.truth.end()) continue;
    ++compared;
    EXPECT_EQ(it->second.source, static_cast<std::uint8_t>(msg::OdometrySource::kGroundTruth));
    max_err = std::max(max_err, distance_to(o.position_m, it->second.position_m[0], it->second.position_m[1],
                                            it->second.position_m[2]));
  }
  EXPECT_EQ(lost, 0) << "VO lost in " << lost << " frames";
  EXPECT_GT(compared, static_cast<int>((w.odom.size() - odom_from) / 2)) << "odometry stamps did not match ground truth";
  EXPECT_LT(max_err, kMaxErrorM) << "VO vs ground truth over " << compared << " frames";
  EXPECT_GT(w.max_features, 30u);

  // Setpoints and the true vehicle went towards the goal.
  ASSERT_GT(w.setpoints.size(), sp_from);
  const double sp_to_goal = distance_to(w.setpoints.back().position_m, 2.0, 0.0, 1.3);
  EXPECT_LT(sp_to_goal, start_to_goal - 1.5) << "setpoints from " << start_to_goal << " m to " << sp_to_goal << " m";
  const double true_to_goal = distance_to(w.truth.rbegin()->second.position_m, 2.0, 0.0, 1.3);
  EXPECT_LT(true_to_goal, true_start_to_goal - 1.5) << "vehicle from " << true_start_to_goal << " m to " << true_to_goal << " m";

  std::printf("hil loop: %d frames compared, max |VO - truth| %.3f m, setpoint %.2f -> %.2f m from the goal\n", compared,
              max_err, start_to_goal, sp_to_goal);
  for (pid_t pid : {setpoint, planner, vio, sim}) EXPECT_EQ(h.stop(pid), 0) << h.all_logs();
  // The bad IMU batches were refused and counted (the DDS history of depth 4 may drop some
  // before apace-vio takes them), and none of the simulator's samples was refused with them:
  // a batch from the future, once taken, would have refused every true sample for 10 s.
  const std::string vio_log = h.log_of(vio);
  EXPECT_GT(stop_line_count(vio_log, "imu_rejected"), 0) << vio_log;
  EXPECT_GT(stop_line_count(vio_log, "gyro_rejected"), 0) << vio_log;
  EXPECT_LE(stop_line_count(vio_log, "gyro_rejected"), static_cast<long long>(bad_imu.estimator_refusable())) << vio_log;
  EXPECT_GT(stop_line_count(vio_log, "gyro_samples"), 1000) << vio_log;
  std::printf("bad imu: %d batches sent, %lld refused by the check, %lld samples refused by the estimator (of %llu "
              "refusable), %lld taken\n",
              bad_imu.sent(), stop_line_count(vio_log, "imu_rejected"), stop_line_count(vio_log, "gyro_rejected"),
              static_cast<unsigned long long>(bad_imu.estimator_refusable()), stop_line_count(vio_log, "gyro_samples"));
}

// apace-launch with launch.sim: the simulator starts first and stops cleanly with the rest.
TEST(HilLoop, LaunchStartsTheSimulator) {
  ProcessHarness h;
  const std::uint32_t domain = test_domain(23);
  const std::string cfg_path = write_hil_config(h, domain, "launch:\n  sim: true\nvio:\n  source: camera_topic\n");
  FlightWatcher w(domain);
  ASSERT_TRUE(w.ok());
  // Emulated, apace-sim renders ~2 pairs/s: at load 6 a 5 s launch ended before the first
  // odometry from apace-vio (passed at load 3), so the launch runs longer there.
  const pid_t launch = h.start("apace-launch", {"--config", cfg_path, "--duration", kEmulated ? "15" : "5"});
  w.wait_for([&] { return !h.running(launch); }, kEmulated ? 40.0 : 20.0);
  const std::string log = h.log_of(launch);
  EXPECT_EQ(h.stop(launch), 0) << h.all_logs();
  EXPECT_NE(log.find("started apace-sim"), std::string::npos) << log;
  EXPECT_LT(log.find("started apace-sim"), log.find("started apace-vio")) << log;
  const auto hist = h.dir() / "histograms" / "apace-sim-loop-histograms.json";
  ASSERT_TRUE(std::filesystem::exists(hist)) << log;
  EXPECT_EQ(ProcessHarness::read(hist).find("\"frames\":0,"), std::string::npos) << ProcessHarness::read(hist);
  EXPECT_FALSE(w.truth.empty()) << "no ground truth from apace-sim";
  EXPECT_FALSE(w.odom.empty()) << "no odometry from apace-vio";
  for (const auto& o : w.odom) EXPECT_EQ(o.source, static_cast<std::uint8_t>(msg::OdometrySource::kVisualOdometry));
}

// vio.source directory: a rendered sequence in the documented layout is replayed at its rate;
// one tracking estimate per pair, then apace-vio stops by itself (exit 0).
TEST(HilLoop, DirectorySourceReplaysARecordedSequence) {
  ProcessHarness h;
  const std::uint32_t domain = test_domain(24);
  const std::string cfg_path = write_hil_config(h, domain, "vio:\n  source: directory\n  directory: recording\n");
  auto scenario = load_scenario((h.dir() / "hil_room.yaml").string());
  ASSERT_TRUE(scenario) << scenario.error().message;
  auto renderer = Renderer::create(*scenario, PinholeCamera::from_spec(scenario->camera), RenderConfig{});
  ASSERT_TRUE(renderer) << renderer.error().message;
  const auto rec = h.dir() / "recording";
  std::filesystem::create_directories(rec / "left");
  std::filesystem::create_directories(rec / "right");
  std::ofstream ts(rec / "timestamps.txt");
  constexpr int kPairs = 40;
  const StereoRig rig;
  Rng noise(5);
  for (int i = 0; i < kPairs; ++i) {  // forward at 0.4 m/s, 20 Hz
    Eigen::Isometry3d T_wb = Eigen::Isometry3d::Identity();
    T_wb.translation() = scenario->start_position_m + Eigen::Vector3d(0.02 * i, 0.0, 0.0);
    cv::Mat l, r;
    ASSERT_TRUE(renderer->render(T_wb * rig.T_body_left(), &noise, &l, nullptr));
    ASSERT_TRUE(renderer->render(T_wb * rig.T_body_right(), &noise, &r, nullptr));
    char name[16];
    std::snprintf(name, sizeof name, "%06d", i);
    ASSERT_TRUE(cv::imwrite((rec / "left" / (std::string(name) + ".png")).string(), l));
    ASSERT_TRUE(cv::imwrite((rec / "right" / (std::string(name) + ".png")).string(), r));
    ts << name << " " << 0.05 * i << "\n";
  }
  ts.close();
  FlightWatcher w(domain);
  ASSERT_TRUE(w.ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const pid_t vio = h.start("apace-vio", {"--config", cfg_path, "--duration", "30"});
  ASSERT_TRUE(w.wait_for([&] { return !h.running(vio); }, 20.0)) << h.all_logs();
  w.wait_for([] { return false; }, 0.2);
  const std::string log = h.log_of(vio);
  EXPECT_EQ(h.stop(vio), 0) << log;
  EXPECT_NE(log.find("end of the recorded sequence"), std::string::npos) << log;
  // Best-effort odometry: samples written before discovery completed are lost; the rest
  // (all but the first pair's, which builds the map) track.
  ASSERT_GE(w.odom.size(), static_cast<std::size_t>(kPairs * 5 / 8)) << log;
  for (std::size_t i = 1; i < w.odom.size(); ++i) {
    EXPECT_EQ(w.odom[i].source, static_cast<std::uint8_t>(msg::OdometrySource::kVisualOdometry));
    EXPECT_EQ(w.odom[i].estimator_state, static_cast<std::uint8_t>(msg::EstimatorState::kTracking)) << i;
    EXPECT_GT(w.odom[i].header.stamp_ns, w.odom[i - 1].header.stamp_ns);
  }
  EXPECT_NEAR(w.odom.back().position_m[0], scenario->start_position_m.x() + 0.02 * (kPairs - 1), 0.05);
  EXPECT_GT(w.max_features, 30u);
}

// apace-vio on a recording of a RAW rig (config/camera_calibration_raw_example.yaml:
// distorted, unequal intrinsics, rotated cameras): the process rectifies at start-up and the
// odometry tracks the body's true position and the direction of its motion. The raw images are resampled from
// a wider pinhole render of each raw camera's pose (960x720, 97 x 81 deg: it covers the
// barrel-distorted view).
TEST(HilLoop, DirectorySourceRectifiesARawRig) {
  ProcessHarness h;
  const std::uint32_t domain = test_domain(27);
  std::string cfg_path = write_hil_config(h, domain, "vio:\n  source: directory\n  directory: recording\n");
  const std::string raw_path = std::string(APACE_SOURCE_DIR) + "/config/camera_calibration_raw_example.yaml";
  {
    std::string text = ProcessHarness::read(cfg_path);
    const std::string shipped = std::string(APACE_SOURCE_DIR) + "/config/camera_calibration.yaml";
    ASSERT_NE(text.find(shipped), std::string::npos);
    text.replace(text.find(shipped), shipped.size(), raw_path);
    std::ofstream(cfg_path) << text;
  }
  auto scenario = load_scenario((h.dir() / "hil_room.yaml").string());
  ASSERT_TRUE(scenario) << scenario.error().message;
  auto raw = load_stereo_calibration(raw_path);
  ASSERT_TRUE(raw) << raw.error().message;
  ASSERT_FALSE(raw->rectified());
  PinholeCamera wide;
  wide.width_px = 960, wide.height_px = 720, wide.fx = wide.fy = 420.0, wide.cx = 479.5, wide.cy = 359.5;
  auto renderer = Renderer::create(*scenario, wide, RenderConfig{});
  ASSERT_TRUE(renderer) << renderer.error().message;
  const cv::Mat map_l = apace::testing::raw_from_render_map(raw->K_left, raw->dist_left, 640, 480, wide);
  const cv::Mat map_r = apace::testing::raw_from_render_map(raw->K_right, raw->dist_right, 640, 480, wide);
  const auto rec = h.dir() / "recording";
  std::filesystem::create_directories(rec / "left");
  std::filesystem::create_directories(rec / "right");
  std::ofstream ts(rec / "timestamps.txt");
  constexpr int kPairs = 40;
  Rng noise(6);
  Eigen::Isometry3d T_wb = Eigen::Isometry3d::Identity();
  T_wb.linear() = Eigen::AngleAxisd(scenario->start_yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d step(0.02, 0.012, 0.006);  // forward, left and up at 20 Hz
  for (int i = 0; i < kPairs; ++i) {
    T_wb.translation() = scenario->start_position_m + step * i;
    cv::Mat l, r, raw_l, raw_r;
    ASSERT_TRUE(renderer->render(T_wb * raw->T_body_left, &noise, &l, nullptr));
    ASSERT_TRUE(renderer->render(T_wb * raw->T_body_right(), &noise, &r, nullptr));
    cv::remap(l, raw_l, map_l, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
    cv::remap(r, raw_r, map_r, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
    char name[16];
    std::snprintf(name, sizeof name, "%06d", i);
    ASSERT_TRUE(cv::imwrite((rec / "left" / (std::string(name) + ".png")).string(), raw_l));
    ASSERT_TRUE(cv::imwrite((rec / "right" / (std::string(name) + ".png")).string(), raw_r));
    ts << name << " " << 0.05 * i << "\n";
  }
  ts.close();
  FlightWatcher w(domain);
  ASSERT_TRUE(w.ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const pid_t vio = h.start("apace-vio", {"--config", cfg_path, "--duration", "30"});
  ASSERT_TRUE(w.wait_for([&] { return !h.running(vio); }, 20.0)) << h.all_logs();
  w.wait_for([] { return false; }, 0.2);
  const std::string log = h.log_of(vio);
  EXPECT_EQ(h.stop(vio), 0) << log;
  EXPECT_NE(log.find("end of the recorded sequence"), std::string::npos) << log;
  ASSERT_GE(w.odom.size(), static_cast<std::size_t>(kPairs * 5 / 8)) << log;
  for (std::size_t i = 1; i < w.odom.size(); ++i)
    EXPECT_EQ(w.odom[i].estimator_state, static_cast<std::uint8_t>(msg::EstimatorState::kTracking)) << i;
  const auto& last = w.odom.back();
  const Eigen::Vector3d last_p(last.position_m[0], last.position_m[1], last.position_m[2]);
  EXPECT_LT((last_p - T_wb.translation()).norm(), 0.05);
  // Direction of the travelled displacement (from the start pose, where the VO starts): a
  // missing fold of the rectifying rotation would turn it.
  const Eigen::Vector3d true_d = T_wb.translation() - scenario->start_position_m, est_d = last_p - scenario->start_position_m;
  const double dir_deg = std::acos(std::clamp(true_d.normalized().dot(est_d.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
  const Eigen::Quaterniond q(last.orientation_xyzw[3], last.orientation_xyzw[0], last.orientation_xyzw[1],
                             last.orientation_xyzw[2]);
  const double att_deg = Eigen::AngleAxisd(q.toRotationMatrix().transpose() * T_wb.linear()).angle() * 180.0 / M_PI;
  std::printf("raw rig through apace-vio: %zu odometry samples, last position error %.3f m, attitude error %.2f deg, "
              "displacement direction error %.2f deg\n",
              w.odom.size(), (last_p - T_wb.translation()).norm(), att_deg, dir_deg);
  EXPECT_LT(att_deg, 0.6);
  // Measured: 0.24 deg; 1.1 deg with the fold left out of the extrinsic.
  EXPECT_LT(dir_deg, 0.6) << "displacement direction error (is the rectifying rotation folded into T_body_left?)";
  EXPECT_GT(w.max_features, 30u);
}

TEST(HilLoop, V4l2WithoutCameraFailsNamingTheDevice) {
  ProcessHarness h;
  const std::uint32_t domain = test_domain(22);
  const std::string cfg = write_hil_config(h, domain, "vio:\n  source: v4l2\n  device: /dev/video-apace-absent\n");
  const pid_t vio = h.start("apace-vio", {"--config", cfg, "--duration", "20"});
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(15);
  while (h.running(vio) && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const std::string log = h.log_of(vio);
  EXPECT_EQ(h.stop(vio), 1) << log;
  EXPECT_NE(log.find("v4l2: cannot open camera /dev/video-apace-absent"), std::string::npos) << log;
}

}  // namespace
}  // namespace apace::rt::testing

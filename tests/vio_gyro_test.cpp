// The stereo VO with a gyroscope, on rendered images: a flight past a rich wall that pitches
// and rolls like a multirotor (±11° at 1 Hz) goes blind for 0.4 s, long enough that the map is
// rebuilt at the prediction (no relocalization). With the gyro the prediction turns as the
// body did and the rebuilt map stays level; extrapolating the last rate through the swing
// leaves it tilted, and the tilt then turns into position error with every metre flown.
// With the accelerometer too (StereoVoConfig::imu), the back end fuses both between keyframes:
// the flight stays as accurate and the window estimates the gyroscope's bias.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "apace/core/rng.hpp"
#include "apace/hil/renderer.hpp"
#include "apace/vio/stereo_vo.hpp"
#include "support/render_scenes.hpp"

namespace apace {
namespace {

Eigen::Isometry3d body_at(double t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const double yaw = 0.785 + 0.1 * std::sin(1.5 * t), pitch = 0.2 * std::sin(2 * M_PI * t),
               roll = 0.15 * std::sin(2 * M_PI * 0.8 * t + 1.0);
  T.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX())).toRotationMatrix();
  T.translation() = Eigen::Vector3d(-4.0 + 1.5 * t, 0.3, 1.4 + 0.1 * std::sin(2.0 * t));
  return T;
}

Eigen::Vector3d body_acceleration(double t) { return {0.0, 0.0, -0.4 * std::sin(2.0 * t)}; }

Eigen::Vector3d body_rate(double t) {
  const double h = 1e-6;
  const Eigen::AngleAxisd d(body_at(t - h).linear().transpose() * body_at(t + h).linear());
  return d.angle() * d.axis() / (2 * h);
}

struct Outcome {
  double rotation_after_deg = 0;  // at the first frame after the blind stretch
  double rotation_end_deg = 0;
  double position_end_m = 0;
  int gyro_frames = 0;
  int lost = 0;
  int imu_factors = 0;  // summed over the back end's solves
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();  // the estimator's, at the end
};

enum class Inertial { kNone, kGyro, kImu };

constexpr int kFrames = 80, kBlindFrom = 30, kBlindTo = 38;  // blank frames [30, 38): 0.4 s

Outcome fly(Inertial inertial) {
  const bool with_gyro = inertial != Inertial::kNone;
  Scenario scene = testing::bare_room({-10, -5, 0}, {10, 5, 4});
  scene.obstacles.push_back(testing::box({0.0, 3.0, 1.5}, {16.0, 0.4, 3.0}, Texture::kRich));
  const PinholeCamera cam = PinholeCamera::from_spec(scene.camera);
  const StereoRig rig;
  auto renderer = Renderer::create(scene, cam, RenderConfig{});
  EXPECT_TRUE(renderer.has_value());
  StereoVoConfig c;
  c.width_px = cam.width_px, c.height_px = cam.height_px;
  c.fx = cam.fx, c.fy = cam.fy, c.cx = cam.cx, c.cy = cam.cy;
  c.baseline_m = rig.baseline_m;
  c.relocalize_s = 0.0;
  c.R_body_cam = rig.T_body_left().linear();
  c.p_body_cam_m = rig.T_body_left().translation();
  c.imu = inertial == Inertial::kImu;
  auto vo = StereoVo::create(c);
  EXPECT_TRUE(vo.has_value());
  Outcome o;
  if (!renderer || !vo) return o;
  EXPECT_TRUE(vo->reset(body_at(0.0) * rig.T_body_left()).has_value());
  Rng noise(7), gyro_noise(11), accel_noise(13);
  const Eigen::Vector3d bias(0.004, -0.003, 0.005);  // ~0.3 deg/s: a consumer MEMS turn-on bias
  int sample = 0;
  for (int i = 0; i < kFrames; ++i) {
    const double t = 0.05 * i;
    for (; with_gyro && 0.0025 * sample <= t; ++sample) {
      const double ts = 0.0025 * sample;
      const Eigen::Vector3d n = 0.005 * Eigen::Vector3d(gyro_noise.normal(), gyro_noise.normal(), gyro_noise.normal());
      if (inertial == Inertial::kGyro) {
        EXPECT_TRUE(vo->add_gyro(ts, body_rate(ts) + bias + n).has_value());
        continue;
      }
      const Eigen::Vector3d g(0.0, 0.0, -9.81);
      const Eigen::Vector3d na = 0.04 * Eigen::Vector3d(accel_noise.normal(), accel_noise.normal(), accel_noise.normal());
      const Eigen::Vector3d f = body_at(ts).linear().transpose() * (body_acceleration(ts) - g) + na;
      EXPECT_TRUE(vo->add_imu(ts, f, body_rate(ts) + bias + n).has_value());
    }
    cv::Mat l, r;
    const Eigen::Isometry3d T_wc = body_at(t) * rig.T_body_left();
    EXPECT_TRUE(renderer->render(T_wc, &noise, &l, nullptr).has_value());
    EXPECT_TRUE(renderer->render(body_at(t) * rig.T_body_right(), &noise, &r, nullptr).has_value());
    if (i >= kBlindFrom && i < kBlindTo) l.setTo(cv::Scalar(128)), r.setTo(cv::Scalar(128));
    auto f = vo->process(l, r, t);
    EXPECT_TRUE(f.has_value());
    if (!f) return o;
    const double rot_deg = Eigen::AngleAxisd(f->T_world_cam.linear().transpose() * T_wc.linear()).angle() * 180.0 / M_PI;
    if (i == kBlindTo) o.rotation_after_deg = rot_deg;
    o.rotation_end_deg = rot_deg;
    o.position_end_m = (f->T_world_cam.translation() - T_wc.translation()).norm();
    o.gyro_frames += f->gyro_predicted ? 1 : 0;
    o.lost += f->lost ? 1 : 0;
    o.imu_factors += f->ba.imu_factors;
  }
  o.gyro_bias = vo->imu_bias().gyro_radps;
  return o;
}

TEST(StereoVoGyro, TheGyroKeepsTheMapRebuiltAfterABlindStretchLevel) {
  const Outcome with = fly(Inertial::kGyro), without = fly(Inertial::kNone);
  std::printf("[ gyro ] after the blind stretch: rotation error %.2f deg with, %.2f without; at the end %.2f / %.2f deg, "
              "position %.3f / %.3f m\n",
              with.rotation_after_deg, without.rotation_after_deg, with.rotation_end_deg, without.rotation_end_deg,
              with.position_end_m, without.position_end_m);
  EXPECT_EQ(with.gyro_frames, kFrames - 1);  // all but the map's first frame
  EXPECT_EQ(without.gyro_frames, 0);
  EXPECT_GE(with.lost, kBlindTo - kBlindFrom);
  EXPECT_GE(without.lost, kBlindTo - kBlindFrom);
  // Measured: 0.97 / 22 deg after the stretch, 0.83 / 52 deg and 0.03 / 1.5 m at the end.
  EXPECT_LT(with.rotation_after_deg, 1.5);
  EXPECT_LT(with.rotation_end_deg, 1.5);
  EXPECT_GT(without.rotation_end_deg, 5.0 * with.rotation_end_deg);
  EXPECT_LT(with.position_end_m, 0.1);
  EXPECT_GT(without.position_end_m, 5.0 * with.position_end_m);
  EXPECT_EQ(with.imu_factors, 0);
}

TEST(StereoVoGyro, TheFusedImuKeepsTheFlightAccurateAndEstimatesTheGyroBias) {
  const Outcome fused = fly(Inertial::kImu);
  const Eigen::Vector3d true_bias(0.004, -0.003, 0.005);
  std::printf("[ imu ] fused: rotation error %.2f deg after the stretch, %.2f at the end, position %.3f m; %d IMU "
              "factors; gyro bias (%.4f, %.4f, %.4f) rad/s, true (%.4f, %.4f, %.4f)\n",
              fused.rotation_after_deg, fused.rotation_end_deg, fused.position_end_m, fused.imu_factors,
              fused.gyro_bias.x(), fused.gyro_bias.y(), fused.gyro_bias.z(), true_bias.x(), true_bias.y(), true_bias.z());
  EXPECT_EQ(fused.gyro_frames, kFrames - 1);
  EXPECT_GT(fused.imu_factors, 20);
  // Measured: 0.58 deg and 0.020 m at the end (gyro alone 0.83 deg, 0.027 m); the bias
  // (0.0028, -0.0001, 0.0033) from the 1.6 s window after the blind stretch: two axes most of
  // the way, the third not observed enough in that window.
  const Outcome gyro = fly(Inertial::kGyro);
  EXPECT_LT(fused.rotation_end_deg, gyro.rotation_end_deg + 0.2);
  EXPECT_LT(fused.position_end_m, gyro.position_end_m + 0.02);
  EXPECT_LT((fused.gyro_bias - true_bias).norm(), 0.65 * true_bias.norm());
}

}  // namespace
}  // namespace apace

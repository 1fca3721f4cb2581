// Simulated IMU: the specific force of a hovering vehicle, the white-noise level at the
// configured rate, the bias random walk's growth, reproducibility and config validation.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "apace/hil/imu_sim.hpp"
#include "apace/hil/vehicle.hpp"

namespace apace {
namespace {

ImuSimulator make_imu(const ImuNoiseConfig& config, std::uint64_t seed) {
  auto imu = ImuSimulator::create(config, seed);
  EXPECT_TRUE(imu.has_value());
  return *imu;
}

VehicleState tilted_hover() {
  VehicleState s;
  s.p = {1.0, 2.0, 1.5};
  s.R = (Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
  return s;
}

TEST(ImuSim, LevelHoverReadsGravityReactionUpAlongBodyZ) {
  ImuSimulator imu = make_imu({}, 1);
  VehicleState s;
  s.R = flat_attitude(Eigen::Vector3d::Zero(), 0.7);  // level, yawed
  Eigen::Vector3d accel_sum = Eigen::Vector3d::Zero(), gyro_sum = Eigen::Vector3d::Zero();
  const int n = 4000;
  for (int k = 0; k < n; ++k) {
    auto m = imu.sample(k * imu.period_s(), s, Eigen::Vector3d::Zero());
    ASSERT_TRUE(m.has_value());
    accel_sum += m->accel_body_mps2;
    gyro_sum += m->gyro_body_radps;
  }
  // An accelerometer at rest measures the support force: +g up, along body +z when level.
  EXPECT_LT((accel_sum / n - Eigen::Vector3d(0, 0, 9.81)).norm(), 0.01);
  EXPECT_LT((gyro_sum / n).norm(), 1e-3);
}

TEST(ImuSim, TiltedAttitudeSeesGravityInTheBodyFrame) {
  ImuNoiseConfig c;
  c.accel_noise_density_mps2_per_sqrt_hz = 1e-9;  // near noise-free: compare the model exactly
  c.accel_bias_random_walk_mps3_per_sqrt_hz = 1e-12;
  ImuSimulator imu = make_imu(c, 2);
  VehicleState s = tilted_hover();
  s.omega = {0.1, -0.2, 0.3};
  const Eigen::Vector3d a_world(0.5, -1.0, 2.0);
  auto m = imu.sample(0.0, s, a_world);
  ASSERT_TRUE(m.has_value());
  const Eigen::Vector3d expected = s.R.transpose() * (a_world + Eigen::Vector3d(0, 0, 9.81));
  EXPECT_LT((m->accel_body_mps2 - expected).norm(), 1e-6);
  // Rolled by +0.3 rad about body x: gravity's reaction has a +y body component.
  EXPECT_GT(imu.sample(0.0025, tilted_hover(), Eigen::Vector3d::Zero())->accel_body_mps2.y(), 2.0);
  EXPECT_LT((m->gyro_body_radps - s.omega).norm(), 0.05);
}

TEST(ImuSim, SteppedAlongAHoveringQuadrotorAveragesToGravity) {
  VehicleParams params;
  params.disturbance_sigma_mps2 = 0.0;  // a still hover: the mean is the gravity reaction alone
  QuadrotorSim sim(params, ControllerGains{}, 5);
  sim.reset(Eigen::Vector3d(0, 0, 1.5), 0.4);
  ImuSimulator imu = make_imu({}, 6);
  FlatReference hover;
  hover.p = {0, 0, 1.5};
  hover.yaw_rad = 0.4;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  const int n = 8000;  // 20 s
  for (int k = 1; k <= n; ++k) {
    const Eigen::Vector3d v_before = sim.state().v;
    sim.step(hover, imu.period_s());
    const Eigen::Vector3d accel_world = (sim.state().v - v_before) / imu.period_s();
    auto m = imu.sample(sim.time_s(), sim.state(), accel_world);
    ASSERT_TRUE(m.has_value());
    sum += m->accel_body_mps2;
  }
  EXPECT_NEAR(sum.z() / n, 9.81, 0.01);
  EXPECT_LT(std::hypot(sum.x() / n, sum.y() / n), 0.01);
}

// Dead reckoning of a manoeuvring, disturbed vehicle from its IMU (true biases removed):
// v += (R f + g) dt follows the simulated velocity up to the integrated white noise.
TEST(ImuSim, SpecificForceIntegratesBackToTheVehicleVelocity) {
  QuadrotorSim sim(VehicleParams{}, ControllerGains{}, 7);
  sim.reset(Eigen::Vector3d(0, 0, 1.5), 0.0);
  ImuSimulator imu = make_imu({}, 8);
  FlatReference target;
  target.p = {3.0, -2.0, 2.5};
  target.yaw_rad = 1.0;
  const double dt = imu.period_s();
  Eigen::Vector3d v = sim.state().v;
  double max_err = 0, max_speed = 0;
  for (int k = 1; k <= 2000; ++k) {  // 5 s
    const Eigen::Vector3d v_before = sim.state().v;
    sim.step(target, dt);
    auto m = imu.sample(sim.time_s(), sim.state(), (sim.state().v - v_before) / dt);
    ASSERT_TRUE(m.has_value());
    v += (sim.state().R * (m->accel_body_mps2 - m->accel_bias_mps2) + Eigen::Vector3d(0, 0, -9.81)) * dt;
    max_err = std::max(max_err, (v - sim.state().v).norm());
    max_speed = std::max(max_speed, sim.state().v.norm());
  }
  EXPECT_GT(max_speed, 1.0);
  EXPECT_LT(max_err, 0.03);  // white noise alone: ~0.04 m/s^2 * dt * sqrt(2000) = 4.5e-3 m/s per axis
}

// Standard deviation of the measurement minus truth minus the true bias: the white noise.
void expect_white_noise_level(double rate_hz) {
  ImuNoiseConfig c;
  c.rate_hz = rate_hz;
  ImuSimulator imu = make_imu(c, 11);
  const VehicleState s = tilted_hover();
  const Eigen::Vector3d f_true = s.R.transpose() * Eigen::Vector3d(0, 0, 9.81);
  double sa = 0, sa2 = 0, sg = 0, sg2 = 0;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    auto m = imu.sample(k / rate_hz, s, Eigen::Vector3d::Zero());
    ASSERT_TRUE(m.has_value());
    const Eigen::Vector3d ea = m->accel_body_mps2 - f_true - m->accel_bias_mps2;
    const Eigen::Vector3d eg = m->gyro_body_radps - s.omega - m->gyro_bias_radps;
    sa += ea.sum(), sa2 += ea.squaredNorm(), sg += eg.sum(), sg2 += eg.squaredNorm();
  }
  const double m3 = 3.0 * n;
  const double std_a = std::sqrt(sa2 / m3 - (sa / m3) * (sa / m3));
  const double std_g = std::sqrt(sg2 / m3 - (sg / m3) * (sg / m3));
  const double want_a = c.accel_noise_density_mps2_per_sqrt_hz * std::sqrt(rate_hz);
  const double want_g = c.gyro_noise_density_radps_per_sqrt_hz * std::sqrt(rate_hz);
  EXPECT_NEAR(std_a / want_a, 1.0, 0.1) << "rate " << rate_hz;
  EXPECT_NEAR(std_g / want_g, 1.0, 0.1) << "rate " << rate_hz;
}

TEST(ImuSim, WhiteNoiseMatchesDensityTimesSqrtRate) {
  expect_white_noise_level(400.0);
  expect_white_noise_level(1000.0);
}

TEST(ImuSim, BiasVarianceGrowsLinearlyWithTheRandomWalkDensity) {
  ImuNoiseConfig c;
  const int seeds = 200, steps = 2000;  // 5 s at 400 Hz
  const VehicleState s = tilted_hover();
  double va_half = 0, va = 0, vg = 0;
  for (int seed = 0; seed < seeds; ++seed) {
    ImuSimulator imu = make_imu(c, 1000 + seed);
    for (int k = 0; k <= steps; ++k) {
      auto m = imu.sample(k / c.rate_hz, s, Eigen::Vector3d::Zero());
      ASSERT_TRUE(m.has_value());
      if (k == steps / 2) va_half += m->accel_bias_mps2.squaredNorm();
      if (k == steps) va += m->accel_bias_mps2.squaredNorm(), vg += m->gyro_bias_radps.squaredNorm();
    }
  }
  const double T = steps / c.rate_hz;
  const double n = 3.0 * seeds;  // the biases start at zero: the mean square is the variance
  const double want_a = c.accel_bias_random_walk_mps3_per_sqrt_hz * c.accel_bias_random_walk_mps3_per_sqrt_hz * T;
  const double want_g = c.gyro_bias_random_walk_radps2_per_sqrt_hz * c.gyro_bias_random_walk_radps2_per_sqrt_hz * T;
  EXPECT_GT(va / n / want_a, 0.7);
  EXPECT_LT(va / n / want_a, 1.4);
  EXPECT_GT(vg / n / want_g, 0.7);
  EXPECT_LT(vg / n / want_g, 1.4);
  EXPECT_GT(va / va_half, 1.5);  // ~T: twice the time, about twice the variance
  EXPECT_LT(va / va_half, 2.7);
}

TEST(ImuSim, SameSeedSameSamples) {
  const VehicleState s = tilted_hover();
  ImuSimulator a = make_imu({}, 42), b = make_imu({}, 42), c = make_imu({}, 43);
  bool differs = false;
  for (int k = 0; k < 100; ++k) {
    const double t = k * a.period_s();
    const ImuSample sa = *a.sample(t, s, Eigen::Vector3d::Zero());
    const ImuSample sb = *b.sample(t, s, Eigen::Vector3d::Zero());
    const ImuSample sc = *c.sample(t, s, Eigen::Vector3d::Zero());
    ASSERT_EQ(sa.accel_body_mps2, sb.accel_body_mps2);
    ASSERT_EQ(sa.gyro_body_radps, sb.gyro_body_radps);
    ASSERT_EQ(sa.accel_bias_mps2, sb.accel_bias_mps2);
    differs = differs || sa.accel_body_mps2 != sc.accel_body_mps2;
  }
  EXPECT_TRUE(differs);
}

TEST(ImuSim, SampleRejectsBadTimeAndInput) {
  ImuSimulator imu = make_imu({}, 3);
  const VehicleState s = tilted_hover();
  ASSERT_TRUE(imu.sample(1.0, s, Eigen::Vector3d::Zero()).has_value());
  EXPECT_FALSE(imu.sample(1.0, s, Eigen::Vector3d::Zero()).has_value());
  EXPECT_FALSE(imu.sample(0.5, s, Eigen::Vector3d::Zero()).has_value());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(imu.sample(1.1, s, Eigen::Vector3d(nan, 0, 0)).has_value());
  VehicleState bad = s;
  bad.omega.x() = nan;
  EXPECT_FALSE(imu.sample(1.1, bad, Eigen::Vector3d::Zero()).has_value());
  EXPECT_TRUE(imu.sample(1.1, s, Eigen::Vector3d::Zero()).has_value());
}

TEST(ImuSim, ValidateRejectsEachBadFieldByName) {
  EXPECT_TRUE(ImuNoiseConfig{}.validate().has_value());
  using Field = double ImuNoiseConfig::*;
  const std::vector<std::pair<Field, std::string>> fields = {
      {&ImuNoiseConfig::rate_hz, "rate_hz"},
      {&ImuNoiseConfig::accel_noise_density_mps2_per_sqrt_hz, "accel_noise_density_mps2_per_sqrt_hz"},
      {&ImuNoiseConfig::gyro_noise_density_radps_per_sqrt_hz, "gyro_noise_density_radps_per_sqrt_hz"},
      {&ImuNoiseConfig::accel_bias_random_walk_mps3_per_sqrt_hz, "accel_bias_random_walk_mps3_per_sqrt_hz"},
      {&ImuNoiseConfig::gyro_bias_random_walk_radps2_per_sqrt_hz, "gyro_bias_random_walk_radps2_per_sqrt_hz"}};
  for (const auto& [field, name] : fields) {
    for (const double v : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
      ImuNoiseConfig c;
      c.*field = v;
      const Status st = c.validate();
      ASSERT_FALSE(st.has_value()) << name << " = " << v;
      EXPECT_EQ(st.error().code, ErrorCode::kInvalidArgument);
      EXPECT_NE(st.error().message.find(name), std::string::npos) << st.error().message;
      EXPECT_FALSE(ImuSimulator::create(c, 1).has_value());
    }
  }
  ImuNoiseConfig c;
  c.rate_hz = 199.0;
  EXPECT_FALSE(c.validate().has_value());
  c.rate_hz = 200.0;
  EXPECT_TRUE(c.validate().has_value());
}

}  // namespace
}  // namespace apace

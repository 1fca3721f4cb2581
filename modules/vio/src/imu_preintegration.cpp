// IMU preintegration between keyframes (see imu_preintegration.hpp).
#include "apace/vio/imu_preintegration.hpp"

#include <cmath>
#include <string>

namespace apace {
namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& w) {
  Eigen::Matrix3d m;
  m << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return m;
}

// Below this angle the closed forms lose digits; their Taylor series are exact to rounding.
constexpr double kSmallAngle = 1e-4;

Eigen::Matrix3d exp_so3(const Eigen::Vector3d& theta) {
  const double a2 = theta.squaredNorm();
  const double a = std::sqrt(a2);
  const Eigen::Matrix3d K = skew(theta);
  const double s = a < kSmallAngle ? 1.0 - a2 / 6.0 : std::sin(a) / a;
  const double c = a < kSmallAngle ? 0.5 - a2 / 24.0 : (1.0 - std::cos(a)) / a2;
  return Eigen::Matrix3d::Identity() + s * K + c * K * K;
}

// Right Jacobian of SO(3): Exp(theta + d) ~ Exp(theta) Exp(Jr(theta) d).
Eigen::Matrix3d right_jacobian(const Eigen::Vector3d& theta) {
  const double a2 = theta.squaredNorm();
  const double a = std::sqrt(a2);
  const Eigen::Matrix3d K = skew(theta);
  const double c1 = a < kSmallAngle ? 0.5 - a2 / 24.0 : (1.0 - std::cos(a)) / a2;
  const double c2 = a < kSmallAngle ? 1.0 / 6.0 - a2 / 120.0 : (a - std::sin(a)) / (a2 * a);
  return Eigen::Matrix3d::Identity() - c1 * K + c2 * K * K;
}

bool positive(double x) { return std::isfinite(x) && x > 0; }

}  // namespace

Status ImuPreintegrationNoise::validate() const {
  if (!positive(accel_noise_density_mps2_per_sqrt_hz)) {
    return make_error(ErrorCode::kInvalidArgument,
                      "imu_preintegration: accel_noise_density_mps2_per_sqrt_hz must be finite and > 0");
  }
  if (!positive(gyro_noise_density_radps_per_sqrt_hz)) {
    return make_error(ErrorCode::kInvalidArgument,
                      "imu_preintegration: gyro_noise_density_radps_per_sqrt_hz must be finite and > 0");
  }
  return {};
}

NavState predict_nav_state(const NavState& start, const ImuDeltas& d, const Eigen::Vector3d& g) noexcept {
  NavState end;
  end.R = start.R * d.dR;
  end.v = start.v + g * d.dt_s + start.R * d.dv;
  end.p = start.p + start.v * d.dt_s + 0.5 * g * d.dt_s * d.dt_s + start.R * d.dp;
  return end;
}

Result<ImuPreintegration> ImuPreintegration::create(const ImuPreintegrationNoise& noise, const ImuBias& bias) {
  if (auto s = noise.validate(); !s) return make_error(s.error().code, s.error().message);
  if (!bias.accel_mps2.allFinite() || !bias.gyro_radps.allFinite()) {
    return make_error(ErrorCode::kInvalidArgument, "imu_preintegration: non-finite bias");
  }
  ImuPreintegration p(noise);
  p.bias_ = bias;
  return p;
}

void ImuPreintegration::clear_deltas() noexcept {
  dR_.setIdentity();
  dv_.setZero();
  dp_.setZero();
  cov_.setZero();
  dR_dbg_.setZero();
  dv_dbg_.setZero();
  dv_dba_.setZero();
  dp_dbg_.setZero();
  dp_dba_.setZero();
  intervals_ = 0;
}

void ImuPreintegration::reset(const ImuBias& bias) noexcept {
  clear_deltas();
  bias_ = bias;
  has_last_ = false;
  t_start_ = t_last_ = 0.0;
}

void ImuPreintegration::restart(const ImuBias& bias) noexcept {
  clear_deltas();
  bias_ = bias;
  t_start_ = t_last_;
}

Status ImuPreintegration::integrate(double t_s, const Eigen::Vector3d& accel_body_mps2,
                                    const Eigen::Vector3d& gyro_body_radps) {
  if (!std::isfinite(t_s) || !accel_body_mps2.allFinite() || !gyro_body_radps.allFinite()) {
    return make_error(ErrorCode::kInvalidArgument, "imu_preintegration: non-finite sample");
  }
  if (has_last_ && !(t_s > t_last_)) {
    return make_error(ErrorCode::kInvalidArgument,
                      "imu_preintegration: sample time " + std::to_string(t_s) + " s is not after the previous one");
  }
  if (!has_last_) {
    t_start_ = t_s;
  } else {
    step(t_s - t_last_, accel_body_mps2, gyro_body_radps);
  }
  accel_last_ = accel_body_mps2;
  gyro_last_ = gyro_body_radps;
  t_last_ = t_s;
  has_last_ = true;
  return {};
}

// One midpoint step from the previous sample (index 0) to the new one (index 1). Every
// right-hand side below uses the state before the step.
void ImuPreintegration::step(double dt, const Eigen::Vector3d& accel1, const Eigen::Vector3d& gyro1) noexcept {
  const Eigen::Vector3d a0 = accel_last_ - bias_.accel_mps2;
  const Eigen::Vector3d a1 = accel1 - bias_.accel_mps2;
  const Eigen::Vector3d theta = dt * (0.5 * (gyro_last_ + gyro1) - bias_.gyro_radps);
  const Eigen::Matrix3d E = exp_so3(theta);
  const Eigen::Matrix3d Jr = right_jacobian(theta);
  const Eigen::Matrix3d R0 = dR_;
  const Eigen::Matrix3d R1 = dR_ * E;
  const Eigen::Matrix3d R_mean = 0.5 * (R0 + R1);
  const Eigen::Matrix3d R0_a0 = R0 * skew(a0);
  const Eigen::Matrix3d R1_a1 = R1 * skew(a1);
  const Eigen::Vector3d acc = 0.5 * (R0 * a0 + R1 * a1);
  const double half_dt2 = 0.5 * dt * dt;

  // Covariance: error state [dphi, dv, dp], noise [rate, specific force] of this interval.
  const Eigen::Matrix3d M = 0.5 * (R0_a0 + R1_a1 * E.transpose());
  const Eigen::Matrix3d Ng = 0.5 * R1_a1 * Jr * dt;
  Matrix9d A = Matrix9d::Identity();
  A.block<3, 3>(0, 0) = E.transpose();
  A.block<3, 3>(3, 0) = -dt * M;
  A.block<3, 3>(6, 0) = -half_dt2 * M;
  A.block<3, 3>(6, 3) = dt * Eigen::Matrix3d::Identity();
  Eigen::Matrix<double, 9, 6> B = Eigen::Matrix<double, 9, 6>::Zero();
  B.block<3, 3>(0, 0) = dt * Jr;
  B.block<3, 3>(3, 0) = -dt * Ng;
  B.block<3, 3>(3, 3) = dt * R_mean;
  B.block<3, 3>(6, 0) = -half_dt2 * Ng;
  B.block<3, 3>(6, 3) = half_dt2 * R_mean;
  const double qg = noise_.gyro_noise_density_radps_per_sqrt_hz * noise_.gyro_noise_density_radps_per_sqrt_hz / dt;
  const double qa = noise_.accel_noise_density_mps2_per_sqrt_hz * noise_.accel_noise_density_mps2_per_sqrt_hz / dt;
  Eigen::Matrix<double, 6, 1> q;
  q << qg, qg, qg, qa, qa, qa;
  cov_ = A * cov_ * A.transpose() + B * q.asDiagonal() * B.transpose();

  // Bias Jacobians (derivatives of the updates below).
  const Eigen::Matrix3d dR_dbg1 = E.transpose() * dR_dbg_ - dt * Jr;
  const Eigen::Matrix3d S = 0.5 * (R0_a0 * dR_dbg_ + R1_a1 * dR_dbg1);
  dp_dbg_ += dt * dv_dbg_ - half_dt2 * S;
  dp_dba_ += dt * dv_dba_ - half_dt2 * R_mean;
  dv_dbg_ -= dt * S;
  dv_dba_ -= dt * R_mean;
  dR_dbg_ = dR_dbg1;

  dp_ += dt * dv_ + half_dt2 * acc;
  dv_ += dt * acc;
  dR_ = R1;
  ++intervals_;
}

ImuDeltas ImuPreintegration::deltas() const noexcept {
  ImuDeltas d;
  d.dR = dR_;
  d.dv = dv_;
  d.dp = dp_;
  d.dt_s = dt_s();
  return d;
}

ImuDeltas ImuPreintegration::deltas(const ImuBias& bias) const noexcept {
  const Eigen::Vector3d dbg = bias.gyro_radps - bias_.gyro_radps;
  const Eigen::Vector3d dba = bias.accel_mps2 - bias_.accel_mps2;
  ImuDeltas d;
  d.dR = dR_ * exp_so3(dR_dbg_ * dbg);
  d.dv = dv_ + dv_dbg_ * dbg + dv_dba_ * dba;
  d.dp = dp_ + dp_dbg_ * dbg + dp_dba_ * dba;
  d.dt_s = dt_s();
  return d;
}

}  // namespace apace

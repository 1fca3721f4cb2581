#pragma once
// On-manifold IMU preintegration between two keyframes (Forster et al., "IMU Preintegration on
// Manifold for Efficient Visual-Inertial Maximum-a-Posteriori Estimation", RSS 2015): the
// relative rotation, velocity and position increments in the first keyframe's body frame,
// independent of its pose and velocity,
//
//   R_j = R_i dR,   v_j = v_i + g dt + R_i dv,   p_j = p_i + v_i dt + 1/2 g dt^2 + R_i dp,
//
// with their 9x9 covariance (error state [dphi, dv, dp], dR_true = dR Exp(dphi)) and the
// Jacobians w.r.t. the biases for first-order correction after a bias update:
// dR(b) = dR Exp(dR_dbg db_g), dv(b) = dv + dv_dbg db_g + dv_dba db_a, dp(b) likewise.
//
// Integration is midpoint between consecutive samples: the bias-corrected rates of the two
// samples are averaged for the rotation step, their rotated specific forces for v and p
// (second order in the sample period; Forster's Euler scheme is first order). The bias
// Jacobians are the exact derivatives of this discrete scheme. The covariance treats the
// averaged rate and specific force of each interval as carrying white noise of variance
// density^2 / dt, which is the continuous-time noise integrated over the interval.
//
// integrate() does not allocate (fixed-size Eigen types only; an error builds its message).
#include <Eigen/Core>

#include "apace/core/error.hpp"

namespace apace {

struct ImuBias {
  Eigen::Vector3d accel_mps2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_radps = Eigen::Vector3d::Zero();
};

// Continuous-time white-noise densities of the measurements (those of the IMU in use).
struct ImuPreintegrationNoise {
  double accel_noise_density_mps2_per_sqrt_hz = 2.0e-3;
  double gyro_noise_density_radps_per_sqrt_hz = 2.5e-4;

  Status validate() const;
};

// A body's navigation state in the world frame: attitude (body to world), velocity, position.
struct NavState {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
};

struct ImuDeltas {
  Eigen::Matrix3d dR = Eigen::Matrix3d::Identity();
  Eigen::Vector3d dv = Eigen::Vector3d::Zero();
  Eigen::Vector3d dp = Eigen::Vector3d::Zero();
  double dt_s = 0.0;
};

// The state at the end of the preintegrated interval from the state at its start.
NavState predict_nav_state(const NavState& start, const ImuDeltas& deltas,
                           const Eigen::Vector3d& gravity_world_mps2) noexcept;

class ImuPreintegration {
 public:
  using Matrix9d = Eigen::Matrix<double, 9, 9>;

  static Result<ImuPreintegration> create(const ImuPreintegrationNoise& noise, const ImuBias& bias = {});

  // Starts empty with the given linearisation bias; the next sample opens the interval.
  void reset(const ImuBias& bias) noexcept;
  // Starts a new interval at the last sample integrated (consecutive keyframes share it).
  void restart(const ImuBias& bias) noexcept;

  // Adds a sample (body-frame specific force and rate) at t_s, after the previous one. The
  // first sample after reset() only opens the interval. Errors: non-finite values, time not
  // increasing; the preintegration is unchanged then.
  Status integrate(double t_s, const Eigen::Vector3d& accel_body_mps2, const Eigen::Vector3d& gyro_body_radps);

  // The increments at the linearisation bias, and corrected to first order for another bias.
  ImuDeltas deltas() const noexcept;
  ImuDeltas deltas(const ImuBias& bias) const noexcept;

  bool started() const noexcept { return has_last_; }
  double t_start_s() const noexcept { return t_start_; }
  double dt_s() const noexcept { return has_last_ ? t_last_ - t_start_ : 0.0; }
  int intervals() const noexcept { return intervals_; }
  const ImuBias& bias() const noexcept { return bias_; }
  const Matrix9d& covariance() const noexcept { return cov_; }
  const Eigen::Matrix3d& dR_dbg() const noexcept { return dR_dbg_; }
  const Eigen::Matrix3d& dv_dbg() const noexcept { return dv_dbg_; }
  const Eigen::Matrix3d& dv_dba() const noexcept { return dv_dba_; }
  const Eigen::Matrix3d& dp_dbg() const noexcept { return dp_dbg_; }
  const Eigen::Matrix3d& dp_dba() const noexcept { return dp_dba_; }

 private:
  explicit ImuPreintegration(const ImuPreintegrationNoise& noise) noexcept : noise_(noise) {}
  void clear_deltas() noexcept;
  void step(double dt, const Eigen::Vector3d& accel1, const Eigen::Vector3d& gyro1) noexcept;

  ImuPreintegrationNoise noise_;
  ImuBias bias_;
  Eigen::Matrix3d dR_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d dv_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d dp_ = Eigen::Vector3d::Zero();
  Matrix9d cov_ = Matrix9d::Zero();
  Eigen::Matrix3d dR_dbg_ = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d dv_dbg_ = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d dv_dba_ = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d dp_dbg_ = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d dp_dba_ = Eigen::Matrix3d::Zero();
  Eigen::Vector3d accel_last_ = Eigen::Vector3d::Zero();  // raw, as measured
  Eigen::Vector3d gyro_last_ = Eigen::Vector3d::Zero();
  double t_start_ = 0.0;
  double t_last_ = 0.0;
  bool has_last_ = false;
  int intervals_ = 0;
};

}  // namespace apace

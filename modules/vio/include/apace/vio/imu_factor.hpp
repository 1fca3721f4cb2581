#pragma once
// Ceres costs that fuse an IMU into the VO's sliding window (sliding_window_ba.hpp): the
// preintegrated increments between two keyframes (imu_preintegration.hpp) against their
// states, the biases' random walk between them, and a prior on a chain's first bias.
//
// A keyframe's state is the left camera's world -> camera pose (q_cw as Eigen coefficients
// x, y, z, w on EigenQuaternionManifold; t_cw), the body's velocity in the world (m/s) and the
// biases b = [accelerometer (m/s^2), gyroscope (rad/s)]. The body frame is the IMU's; the
// camera sits in it at (R_body_cam, p_body_cam). With R_wb, p_wb the body's pose and
// db = b_i - b_lin (the preintegration's linearization bias), the residual is
//
//   r_R = Log( (dR Exp(dR_dbg db_g))^T R_wb_i^T R_wb_j )
//   r_v = R_wb_i^T (v_j - v_i - g dt) - (dv + dv_dbg db_g + dv_dba db_a)
//   r_p = R_wb_i^T (p_j - p_i - v_i dt - g dt^2 / 2) - (dp + dp_dbg db_g + dp_dba db_a)
//
// whitened by the preintegration's covariance (Forster et al. 2015, eqs. 44-45). Jacobians by
// automatic differentiation; tests/imu_factor_test.cpp checks them with Ceres's
// GradientChecker.
#include <ceres/cost_function.h>

#include <Eigen/Core>
#include <memory>

#include "apace/vio/imu_preintegration.hpp"

namespace apace {

struct ImuExtrinsics {
  Eigen::Matrix3d R_body_cam = Eigen::Matrix3d::Identity();  // the left camera's axes in the body frame
  Eigen::Vector3d p_body_cam_m = Eigen::Vector3d::Zero();    // its optical centre in the body frame
};

// Parameter blocks: q_cw_i (4), t_cw_i (3), v_i (3), b_i (6), q_cw_j, t_cw_j, v_j (the
// increments are corrected with b_i; b_j enters through the walk cost); 9 residuals. Nothing when the
// preintegration's covariance is not positive definite.
std::unique_ptr<ceres::CostFunction> make_imu_cost(const ImuPreintegration& preintegration, const ImuExtrinsics& extrinsics,
                                                   const Eigen::Vector3d& gravity_world_mps2);

// b_j - b_i against the random walk over dt_s (densities per sqrt(Hz)); blocks b_i, b_j (6).
std::unique_ptr<ceres::CostFunction> make_bias_walk_cost(double dt_s, double accel_walk_mps3_per_sqrt_hz,
                                                         double gyro_walk_radps2_per_sqrt_hz);

// b against zero with the sensor's turn-on bias as its sigma; block b (6).
std::unique_ptr<ceres::CostFunction> make_bias_prior_cost(double accel_sigma_mps2, double gyro_sigma_radps);

}  // namespace apace

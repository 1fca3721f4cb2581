// IMU costs of the sliding window (see imu_factor.hpp).
#include "apace/vio/imu_factor.hpp"

#include <ceres/autodiff_cost_function.h>
#include <ceres/normal_prior.h>
#include <ceres/rotation.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace apace {
namespace {

template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
template <typename T>
using Mat3 = Eigen::Matrix<T, 3, 3>;

struct ImuCost {
  ImuDeltas at_lin;  // the increments at the linearization bias
  Eigen::Matrix3d dR_dbg, dv_dbg, dv_dba, dp_dbg, dp_dba;
  Eigen::Vector3d ba_lin, bg_lin;
  Eigen::Matrix<double, 9, 9> sqrt_information;
  Eigen::Matrix3d R_cam_body;  // R_body_cam^T
  Eigen::Vector3d p_body_cam;
  Eigen::Vector3d gravity;

  template <typename T>
  void body_pose(const T* q_cw, const T* t_cw, Mat3<T>* R_wb, Vec3<T>* p_wb) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q(q_cw);
    const Eigen::Map<const Vec3<T>> t(t_cw);
    const Mat3<T> R_wc = q.toRotationMatrix().transpose();
    *R_wb = R_wc * R_cam_body.cast<T>();
    *p_wb = -(R_wc * t) - *R_wb * p_body_cam.cast<T>();
  }

  template <typename T>
  bool operator()(const T* q_i, const T* t_i, const T* v_i_, const T* b_i, const T* q_j, const T* t_j, const T* v_j_,
                  T* residual) const {
    Mat3<T> R_i, R_j;
    Vec3<T> p_i, p_j;
    body_pose(q_i, t_i, &R_i, &p_i);
    body_pose(q_j, t_j, &R_j, &p_j);
    const Eigen::Map<const Vec3<T>> v_i(v_i_), v_j(v_j_);
    const Vec3<T> dba = Eigen::Map<const Vec3<T>>(b_i) - ba_lin.cast<T>();
    const Vec3<T> dbg = Eigen::Map<const Vec3<T>>(b_i + 3) - bg_lin.cast<T>();
    const Vec3<T> phi = dR_dbg.cast<T>() * dbg;
    Mat3<T> exp_phi;
    ceres::AngleAxisToRotationMatrix(phi.data(), exp_phi.data());
    const Mat3<T> error_R = (at_lin.dR.cast<T>() * exp_phi).transpose() * R_i.transpose() * R_j;
    Eigen::Matrix<T, 9, 1> e;
    ceres::RotationMatrixToAngleAxis(error_R.data(), e.data());
    const T dt(at_lin.dt_s);
    const Vec3<T> g = gravity.cast<T>();
    e.template segment<3>(3) = R_i.transpose() * (v_j - v_i - g * dt) -
                               (at_lin.dv.cast<T>() + dv_dbg.cast<T>() * dbg + dv_dba.cast<T>() * dba);
    e.template segment<3>(6) = R_i.transpose() * (p_j - p_i - v_i * dt - T(0.5) * g * dt * dt) -
                               (at_lin.dp.cast<T>() + dp_dbg.cast<T>() * dbg + dp_dba.cast<T>() * dba);
    Eigen::Map<Eigen::Matrix<T, 9, 1>> r(residual);
    r = sqrt_information.cast<T>() * e;
    return true;
  }
};

struct BiasWalkCost {
  Eigen::Matrix<double, 6, 1> inverse_sigma;

  template <typename T>
  bool operator()(const T* b_i, const T* b_j, T* residual) const {
    for (int k = 0; k < 6; ++k) residual[k] = T(inverse_sigma[k]) * (b_j[k] - b_i[k]);
    return true;
  }
};

}  // namespace

std::unique_ptr<ceres::CostFunction> make_imu_cost(const ImuPreintegration& preintegration, const ImuExtrinsics& extrinsics,
                                                   const Eigen::Vector3d& gravity_world_mps2) {
  const Eigen::LLT<Eigen::Matrix<double, 9, 9>> cov(preintegration.covariance());
  if (cov.info() != Eigen::Success || !(preintegration.dt_s() > 0)) return nullptr;
  // information = cov^-1 = L^-T L^-1, so its square root is L^-1.
  const Eigen::Matrix<double, 9, 9> sqrt_information =
      cov.matrixL().solve(Eigen::Matrix<double, 9, 9>::Identity());
  if (!sqrt_information.allFinite()) return nullptr;
  auto* cost = new ImuCost{preintegration.deltas(),
                           preintegration.dR_dbg(),
                           preintegration.dv_dbg(),
                           preintegration.dv_dba(),
                           preintegration.dp_dbg(),
                           preintegration.dp_dba(),
                           preintegration.bias().accel_mps2,
                           preintegration.bias().gyro_radps,
                           sqrt_information,
                           extrinsics.R_body_cam.transpose(),
                           extrinsics.p_body_cam_m,
                           gravity_world_mps2};
  return std::make_unique<ceres::AutoDiffCostFunction<ImuCost, 9, 4, 3, 3, 6, 4, 3, 3>>(cost);
}

std::unique_ptr<ceres::CostFunction> make_bias_walk_cost(double dt_s, double accel_walk_mps3_per_sqrt_hz,
                                                         double gyro_walk_radps2_per_sqrt_hz) {
  constexpr double kMinDt_s = 1e-3;  // keeps the weight finite for keyframes close in time
  const double root_dt = std::sqrt(std::max(dt_s, kMinDt_s));
  auto* cost = new BiasWalkCost;
  cost->inverse_sigma.head<3>().setConstant(1.0 / (accel_walk_mps3_per_sqrt_hz * root_dt));
  cost->inverse_sigma.tail<3>().setConstant(1.0 / (gyro_walk_radps2_per_sqrt_hz * root_dt));
  return std::make_unique<ceres::AutoDiffCostFunction<BiasWalkCost, 6, 6, 6>>(cost);
}

std::unique_ptr<ceres::CostFunction> make_bias_prior_cost(double accel_sigma_mps2, double gyro_sigma_radps) {
  Eigen::VectorXd inverse_sigma(6);
  inverse_sigma << Eigen::Vector3d::Constant(1.0 / accel_sigma_mps2), Eigen::Vector3d::Constant(1.0 / gyro_sigma_radps);
  const ceres::Matrix A = inverse_sigma.asDiagonal();
  return std::make_unique<ceres::NormalPrior>(A, ceres::Vector::Zero(6));
}

}  // namespace apace

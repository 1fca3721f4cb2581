// Quadrotor model and tracking controller (see vehicle.hpp).
#include "apace/hil/vehicle.hpp"

#include <algorithm>
#include <cmath>

#include "apace/visibility/camera_axes.hpp"

namespace apace {
namespace {

Eigen::Vector3d vee(const Eigen::Matrix3d& m) { return {m(2, 1), m(0, 2), m(1, 0)}; }

}  // namespace

Eigen::Matrix3d flat_attitude(const Eigen::Vector3d& acc_mps2, double yaw_rad) noexcept {
  const CameraAxes ax = camera_axes(thrust_axis(acc_mps2), yaw_rad);
  Eigen::Matrix3d r;
  r.col(0) = ax.n2;
  r.col(1) = ax.n3;
  r.col(2) = ax.n1;
  return r;
}

QuadrotorSim::QuadrotorSim(const VehicleParams& params, const ControllerGains& gains, std::uint64_t seed) noexcept
    : params_(params), gains_(gains), rng_(seed) {}

void QuadrotorSim::reset(const Trajectory& traj) noexcept {
  t_ = 0.0;
  state_.p = traj.position.position(0.0);
  state_.v = traj.position.velocity(0.0);
  state_.R = flat_attitude(traj.position.acceleration(0.0), traj.yaw.position(0.0)(0));
  state_.omega.setZero();
  disturbance_.setZero();
}

void QuadrotorSim::reset(const Eigen::Vector3d& p, double yaw_rad) noexcept {
  t_ = 0.0;
  state_.p = p;
  state_.v.setZero();
  state_.R = flat_attitude(Eigen::Vector3d::Zero(), yaw_rad);
  state_.omega.setZero();
  disturbance_.setZero();
}

void QuadrotorSim::step(const Trajectory& traj, double dt_s) noexcept {
  const double t = std::min(t_, traj.duration_s());
  const bool ended = t_ >= traj.duration_s();
  FlatReference ref;
  ref.p = traj.position.position(t);
  ref.v = ended ? Eigen::Vector3d::Zero() : traj.position.velocity(t);
  ref.a = ended ? Eigen::Vector3d::Zero() : traj.position.acceleration(t);
  ref.yaw_rad = traj.yaw.position(t)(0);
  ref.yaw_rate_radps = ended ? 0.0 : traj.yaw.velocity(t)(0);
  step(ref, dt_s);
}

void QuadrotorSim::step(const FlatReference& ref, double dt_s) noexcept {
  const Eigen::Vector3d& p_ref = ref.p;
  const Eigen::Vector3d& v_ref = ref.v;
  const Eigen::Vector3d& a_ref = ref.a;
  const double yaw_ref = ref.yaw_rad;
  const Eigen::Vector3d g(0, 0, -kGravity_mps2);

  // Controller: desired acceleration with drag compensation, thrust along body z, body rates
  // from the attitude error (geometric SO(3) error).
  const Eigen::Vector3d a_des = a_ref + gains_.kp * (p_ref - state_.p) + gains_.kv * (v_ref - state_.v) +
                                params_.drag_per_s * state_.v;
  const Eigen::Matrix3d R_des = flat_attitude(a_des, yaw_ref);
  const Eigen::Vector3d f = a_des - g;
  const double thrust = std::clamp(f.dot(state_.R.col(2)), 0.0, params_.max_thrust_acc_mps2);
  const Eigen::Vector3d e_r = 0.5 * vee(R_des.transpose() * state_.R - state_.R.transpose() * R_des);
  // Feed-forward of the reference yaw rate (about world z, expressed in the body).
  const double yaw_rate_ref = ref.yaw_rate_radps;
  Eigen::Vector3d omega_cmd = -gains_.kr * e_r + state_.R.transpose() * Eigen::Vector3d(0, 0, yaw_rate_ref);
  for (int i = 0; i < 3; ++i) omega_cmd[i] = std::clamp(omega_cmd[i], -params_.max_rate_radps, params_.max_rate_radps);

  // Disturbance (Ornstein-Uhlenbeck, exact discretisation).
  const double tau = params_.disturbance_time_constant_s;
  const double phi = std::exp(-dt_s / tau);
  const double q = params_.disturbance_sigma_mps2 * std::sqrt(1.0 - phi * phi);
  for (int i = 0; i < 3; ++i) disturbance_[i] = phi * disturbance_[i] + q * rng_.normal();

  // Rigid body, semi-implicit Euler; attitude through the exponential map.
  const Eigen::Vector3d acc = thrust * state_.R.col(2) + g - params_.drag_per_s * state_.v + disturbance_;
  state_.v += dt_s * acc;
  state_.p += dt_s * state_.v;
  const double alpha = 1.0 - std::exp(-dt_s / params_.rate_time_constant_s);
  state_.omega += alpha * (omega_cmd - state_.omega);
  const Eigen::Vector3d w = state_.omega * dt_s;
  const double angle = w.norm();
  if (angle > 1e-12) state_.R = state_.R * Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
  // Re-orthonormalise against drift.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(state_.R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  state_.R = svd.matrixU() * svd.matrixV().transpose();
  t_ += dt_s;
}

}  // namespace apace

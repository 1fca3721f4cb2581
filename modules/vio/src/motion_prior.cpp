// Constant-velocity motion prior (see motion_prior.hpp).
#include "apace/vio/motion_prior.hpp"

#include <algorithm>
#include <cmath>

namespace apace {
namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Vector3d log_rotation(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

Eigen::Matrix3d exp_rotation(const Eigen::Vector3d& w) {
  const double a = w.norm();
  return a > 0 ? Eigen::AngleAxisd(a, w / a).toRotationMatrix() : Eigen::Matrix3d::Identity();
}

}  // namespace

void MotionPrior::reset(const Eigen::Isometry3d& T_world_cam, double t_s) {
  last_ = T_world_cam;
  t_last_ = t_s;
  has_last_ = true;
  t_measured_ = t_s;
  has_velocity_ = false;
  has_rotation_ = false;
  v_world_.setZero();
  w_cam_.setZero();
}

void MotionPrior::measured(const Eigen::Isometry3d& T_world_cam, double t_s) {
  const double dt = t_s - t_last_;
  if (has_last_ && dt > 0) {
    v_world_ = (T_world_cam.translation() - last_.translation()) / dt;
    w_cam_ = log_rotation(last_.linear().transpose() * T_world_cam.linear()) / dt;
    has_velocity_ = true;
  }
  last_ = T_world_cam;
  t_last_ = t_measured_ = t_s;
  has_last_ = true;
  has_rotation_ = false;
}

void MotionPrior::anchored(const Eigen::Isometry3d& P, double t_s) {
  last_ = P;
  t_last_ = t_s;
  has_rotation_ = false;
}

void MotionPrior::measured_rotation(double t_s, const Eigen::Matrix3d& dR_cam) {
  has_rotation_ = true;
  rotation_t_ = t_s;
  rotation_ = dR_cam;
}

void MotionPrior::correct(const Eigen::Isometry3d& delta) {
  last_ = delta * last_;
  v_world_ = delta.linear() * v_world_;
}

Eigen::Isometry3d MotionPrior::predict(double t_s) const {
  const double dt = std::max(0.0, std::min(t_s, t_measured_ + config_.max_predict_s) - t_last_);
  Eigen::Isometry3d T = last_;
  const bool gyro = has_rotation_ && t_s == rotation_t_;
  if (has_velocity_ && dt > 0) {
    T.translation() += dt * v_world_;
    if (!gyro) T.linear() = last_.linear() * exp_rotation(dt * w_cam_);
  }
  if (gyro) T.linear() = last_.linear() * rotation_;
  return T;
}

namespace {

bool within_gate(const MotionPriorConfig& c, const Eigen::Isometry3d& P, const Eigen::Isometry3d& T, double age) {
  const double dp = (T.translation() - P.translation()).norm();
  const double da = Eigen::AngleAxisd(P.linear().transpose() * T.linear()).angle() * 180.0 / kPi;
  return dp <= c.gate_m + c.gate_growth_mps * age && da <= c.gate_deg + c.gate_growth_dps * age;
}

}  // namespace

bool MotionPrior::consistent(const Eigen::Isometry3d& T_world_cam, double t_s) const {
  if (!has_velocity_) return true;
  return within_gate(config_, predict(t_s), T_world_cam, std::max(0.0, t_s - t_last_));
}

bool MotionPrior::within_frame_gate(const Eigen::Isometry3d& from, const Eigen::Isometry3d& to) const {
  return within_gate(config_, from, to, 0.0);
}

bool MotionPrior::consistent_since_measured(const Eigen::Isometry3d& T_world_cam, double t_s) const {
  return within_gate(config_, predict(t_s), T_world_cam, std::max(0.0, t_s - t_measured_));
}

}  // namespace apace

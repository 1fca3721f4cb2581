#pragma once
// Constant-velocity motion prior of the stereo VO: the camera's linear velocity (map frame)
// and angular velocity (camera frame) from the last two measured poses, extrapolated to a
// frame's time. It guides KLT (where a map point should appear), starts the pose refinement
// and gates it: a measured pose too far from the prediction is a jump (the aliasing of a
// repetitive texture), rejected and counted by the caller.
//
// While no pose is measured the prediction continues for at most max_predict_s past the last
// measured pose; after that it holds the pose reached then (zero velocity) until a
// measurement resumes. The gate widens with the time since the last measured or anchored pose.
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace apace {

struct MotionPriorConfig {
  double max_predict_s = 1.0;    // predict this long past the last measured pose, then hold
  double gate_m = 0.1;           // |p_measured - p_predicted| above this: a jump
  double gate_deg = 3.0;         // rotation angle between measured and predicted above this: a jump
  double gate_growth_mps = 2.0;  // the translation gate widens by this per second since the last measurement
  double gate_growth_dps = 60.0; // the rotation gate widens by this (deg per second)
};

class MotionPrior {
 public:
  explicit MotionPrior(const MotionPriorConfig& config = {}) : config_(config) {}

  // Forgets the velocity; the next measurement is the first.
  void reset(const Eigen::Isometry3d& T_world_cam, double t_s);
  // A measured pose at time t_s (strictly after the last one).
  void measured(const Eigen::Isometry3d& T_world_cam, double t_s);
  // A frame without a measurement whose map was rebuilt at the predicted pose P: the next
  // measurement is relative to that map, so its velocity is taken against P (one frame of
  // true motion), not against the last measured pose across the prediction's own travel. The
  // velocity and the prediction horizon (max_predict_s after the last measurement) are kept.
  void anchored(const Eigen::Isometry3d& P, double t_s);
  // The estimate was corrected by T_new = delta * T_old (the back end): the last pose and the
  // velocity move with it.
  void correct(const Eigen::Isometry3d& delta);
  // The camera's rotation from the last pose's time to t_s as measured (a gyroscope):
  // predict(t_s) turns by it instead of extrapolating the rate, also past max_predict_s.
  // Forgotten at the next measured, anchored or reset pose.
  void measured_rotation(double t_s, const Eigen::Matrix3d& dR_cam);

  Eigen::Isometry3d predict(double t_s) const;
  // Whether a measured pose at t_s is consistent with the prediction (always true until a
  // velocity is known: two measurements in a row).
  bool consistent(const Eigen::Isometry3d& T_world_cam, double t_s) const;
  // The same with the gate widened for the time since the last real measurement (not the
  // last anchor): what a pose measured against the map from before a loss must meet.
  bool consistent_since_measured(const Eigen::Isometry3d& T_world_cam, double t_s) const;
  // Whether moving a pose from `from` to `to` (a correction) stays within one frame's gate.
  bool within_frame_gate(const Eigen::Isometry3d& from, const Eigen::Isometry3d& to) const;

  bool has_velocity() const noexcept { return has_velocity_; }
  double time_since_measured(double t_s) const noexcept { return t_s - t_last_; }
  const Eigen::Vector3d& velocity_world() const noexcept { return v_world_; }
  const Eigen::Vector3d& rate_cam() const noexcept { return w_cam_; }

 private:
  MotionPriorConfig config_;
  Eigen::Isometry3d last_ = Eigen::Isometry3d::Identity();
  double t_last_ = 0.0;
  bool has_last_ = false;
  bool has_velocity_ = false;
  double t_measured_ = 0.0;  // the last real measurement (the prediction horizon starts there)
  bool has_rotation_ = false;  // measured_rotation() for rotation_t_
  double rotation_t_ = 0.0;
  Eigen::Matrix3d rotation_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d v_world_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d w_cam_ = Eigen::Vector3d::Zero();
};

}  // namespace apace

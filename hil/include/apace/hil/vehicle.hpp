#pragma once
// A simple quadrotor: rigid body driven by collective thrust and body rates, with linear drag,
// a first-order body-rate response and a seeded random force disturbance (the tracking noise),
// and a geometric tracking controller that follows a planned trajectory (position, velocity,
// acceleration, yaw) from the simulated state. The ground truth of an evaluation is this
// simulated state. World ENU, body FLU (thrust along body +z).
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "apace/core/rng.hpp"
#include "apace/planner/trajectory.hpp"

namespace apace {

struct VehicleParams {
  double mass_kg = 1.0;
  double drag_per_s = 0.3;            // linear drag acceleration per unit velocity
  double rate_time_constant_s = 0.03; // body-rate response to the command
  double max_thrust_acc_mps2 = 30.0;  // collective thrust limit (per unit mass)
  double max_rate_radps = 6.0;
  // Tracking noise: an Ornstein-Uhlenbeck force disturbance (per unit mass), seeded.
  double disturbance_sigma_mps2 = 0.3;
  double disturbance_time_constant_s = 0.5;
};

struct ControllerGains {
  double kp = 6.0;    // position, 1/s^2
  double kv = 4.0;    // velocity, 1/s
  double kr = 10.0;   // attitude error to body rate, 1/s (plus yaw-rate feed-forward)
};

struct VehicleState {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // body to world
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();  // body rates
};

// Reference attitude of the flat state (a, yaw): body z along a - g, body x the optical axis
// n2 of visibility/camera_axes.hpp (the camera convention shared with the planner).
Eigen::Matrix3d flat_attitude(const Eigen::Vector3d& acc_mps2, double yaw_rad) noexcept;

// A flat-output reference for one instant: what a trajectory sample or a setpoint gives.
struct FlatReference {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;
  double yaw_rate_radps = 0.0;
};

class QuadrotorSim {
 public:
  QuadrotorSim(const VehicleParams& params, const ControllerGains& gains, std::uint64_t seed) noexcept;
  // Starts on the trajectory at t = 0 (position, velocity and flat attitude of the reference).
  void reset(const Trajectory& traj) noexcept;
  // Starts at rest, hovering at p with the given yaw.
  void reset(const Eigen::Vector3d& p, double yaw_rad) noexcept;
  // Advances by dt_s tracking the reference at the current time (held at the end).
  void step(const Trajectory& traj, double dt_s) noexcept;
  // Advances by dt_s tracking a fixed reference (a setpoint).
  void step(const FlatReference& ref, double dt_s) noexcept;
  const VehicleState& state() const noexcept { return state_; }
  double time_s() const noexcept { return t_; }

 private:
  VehicleParams params_;
  ControllerGains gains_;
  Rng rng_;
  VehicleState state_;
  Eigen::Vector3d disturbance_ = Eigen::Vector3d::Zero();
  double t_ = 0.0;
};

}  // namespace apace

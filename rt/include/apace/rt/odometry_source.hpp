#pragma once
// Where apace-vio's odometry comes from. The seam for the visual-odometry estimator: a
// VisualOdometrySource (camera frames in, modules/vio estimator inside) will implement the
// same interface. Until then SimulatedOdometrySource stands in, and every sample it makes
// says so (Odometry_.source = simulated).
#include <cstdint>

#include "apace/core/rng.hpp"
#include "apace/rt/messages.hpp"

namespace apace::rt {

class OdometrySource {
 public:
  virtual ~OdometrySource() = default;
  // Fills `out` for time now_ns; false when no estimate exists (yet). No allocation.
  virtual bool estimate(std::uint64_t now_ns, msg::Odometry& out) noexcept = 0;
};

// SIMULATED odometry: the vehicle is assumed to track the last setpoint perfectly (a
// stand-in for the autopilot and the vehicle), starting at rest at the scenario's start
// pose; Gaussian noise of the configured standard deviation is added per axis.
class SimulatedOdometrySource final : public OdometrySource {
 public:
  SimulatedOdometrySource(const double start_position_m[3], double start_yaw_rad, double position_noise_m,
                          double velocity_noise_mps, std::uint64_t seed) noexcept;
  // The ground truth follows this setpoint from now on.
  void track(const msg::Setpoint& sp) noexcept;
  bool estimate(std::uint64_t now_ns, msg::Odometry& out) noexcept override;

 private:
  double position_m_[3];
  double velocity_mps_[3] = {0, 0, 0};
  double yaw_rad_;
  double yaw_rate_radps_ = 0.0;
  double position_noise_m_;
  double velocity_noise_mps_;
  Rng rng_;
  std::uint64_t seq_ = 0;
};

}  // namespace apace::rt

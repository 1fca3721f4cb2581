#pragma once
// The estimator's state as guidance uses it: position, velocity and heading in the map frame
// (ENU), stamped with the CLOCK_MONOTONIC time it is for. rt/ fills it from Odometry_.
#include <cstdint>

namespace apace::guidance {

struct VehicleState {
  std::uint64_t stamp_ns = 0;
  double position_m[3] = {0, 0, 0};
  double velocity_mps[3] = {0, 0, 0};
  double yaw_rad = 0.0;  // heading: rotation about ENU z
};

}  // namespace apace::guidance

#pragma once
// apace-sim: the world and the vehicle for hardware-in-the-loop runs of the real-time
// processes. Subscribes rt/apace/setpoint; the quadrotor model (vehicle.hpp) flies towards
// the latest setpoint (position, velocity, acceleration, yaw, yaw rate) with the tracking
// controller, integrated in wall-clock time at 2 ms steps; at sim.camera_rate_hz (default: the
// scenario's camera rate) the stereo pair is rendered from the true pose through the rig
// (renderer.hpp StereoRig, the numbers of config/camera_calibration.yaml) and published on
// rt/apace/camera/frames, and the true state on rt/apace/sim/ground_truth (Odometry_,
// source = ground_truth). Before the first setpoint the vehicle hovers at the scenario's start.
// The loop is not hard real-time (rendering allocates nothing per frame, but takes 5-15 ms
// per image); a vehicle that leaves the room ends the process with an error.
#include "apace/rt/process_common.hpp"

namespace apace {

int run_sim(const rt::CommonOptions& options);

}  // namespace apace

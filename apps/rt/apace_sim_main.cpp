// apace-sim: simulated vehicle + rendered stereo camera for hardware-in-the-loop runs:
// rt/apace/setpoint in; rt/apace/camera/frames and rt/apace/sim/ground_truth out.
#include "apace/hil/sim_process.hpp"
#include "rt_cli.hpp"

int main(int argc, char** argv) {
  int code = 0;
  const auto options = apace::app::parse_rt_cli(
      argc, argv, "apace-sim",
      "simulated vehicle + rendered stereo camera: flies towards rt/apace/setpoint, publishes rt/apace/camera/frames "
      "and rt/apace/sim/ground_truth",
      &code);
  if (!options) return code;
  return apace::run_sim(*options);
}

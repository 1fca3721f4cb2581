// apace-vio: odometry (rt/apace/vio/odometry) and tracked features (rt/apace/vio/features)
// from the source vio.source names: simulated, or visual odometry on camera_topic /
// directory / v4l2 stereo pairs.
#include "apace/rt/processes.hpp"
#include "rt_cli.hpp"

int main(int argc, char** argv) {
  int code = 0;
  const auto options = apace::app::parse_rt_cli(
      argc, argv, "apace-vio",
      "odometry + features from vio.source: simulated, or stereo visual odometry on camera_topic, directory or v4l2 frames",
      &code);
  if (!options) return code;
  return apace::rt::run_vio(*options);
}

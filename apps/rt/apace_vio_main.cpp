// apace-vio: simulated odometry source (until modules/vio lands): publishes rt/apace/vio/odometry.
#include "apace/rt/processes.hpp"
#include "rt_cli.hpp"

int main(int argc, char** argv) {
  int code = 0;
  const auto options = apace::app::parse_rt_cli(argc, argv, "apace-vio", "simulated odometry source (until modules/vio lands): publishes rt/apace/vio/odometry", &code);
  if (!options) return code;
  return apace::rt::run_vio(*options);
}

// apace-planner: replans towards the latest goal and publishes rt/apace/planner/trajectory and status.
#include "apace/rt/processes.hpp"
#include "rt_cli.hpp"

int main(int argc, char** argv) {
  int code = 0;
  const auto options = apace::app::parse_rt_cli(argc, argv, "apace-planner", "replans towards the latest goal and publishes rt/apace/planner/trajectory and status", &code);
  if (!options) return code;
  return apace::rt::run_planner(*options);
}

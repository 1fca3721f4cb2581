// apace-setpoint: samples the latest valid trajectory at a fixed rate and publishes rt/apace/setpoint.
#include "apace/rt/processes.hpp"
#include "rt_cli.hpp"

int main(int argc, char** argv) {
  int code = 0;
  const auto options = apace::app::parse_rt_cli(argc, argv, "apace-setpoint", "samples the latest valid trajectory at a fixed rate and publishes rt/apace/setpoint", &code);
  if (!options) return code;
  return apace::rt::run_setpoint(*options);
}

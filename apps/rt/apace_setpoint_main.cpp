// apace-setpoint: samples the latest valid trajectory at a fixed rate, publishes rt/apace/setpoint
// and, with setpoint.link configured, hands each setpoint to the autopilot link (drivers/).
#include "apace/rt/processes.hpp"
#include "rt_cli.hpp"
#if APACE_WITH_AUTOPILOT_LINKS
#include "apace/drivers/setpoint_link.hpp"
#endif

int main(int argc, char** argv) {
  int code = 0;
  const auto options = apace::app::parse_rt_cli(
      argc, argv, "apace-setpoint",
      "samples the latest valid trajectory at a fixed rate, publishes rt/apace/setpoint and hands it to the "
      "autopilot link (setpoint.link: none | cyphal | px4)",
      &code);
  if (!options) return code;
#if APACE_WITH_AUTOPILOT_LINKS
  return apace::rt::run_setpoint(*options, apace::drivers::make_setpoint_sink);
#else
  return apace::rt::run_setpoint(*options);
#endif
}

#pragma once
// The bodies of the real-time processes; apps/ mains parse the command line and call these.
// Each returns the process exit status (0 clean stop, 1 runtime failure, 2 bad config).
#include "apace/rt/process_common.hpp"

namespace apace::rt {

int run_vio(const CommonOptions& options);       // apace-vio (library apace_rt_vio: needs OpenCV)
int run_planner(const CommonOptions& options);   // apace-planner
int run_setpoint(const CommonOptions& options);  // apace-setpoint

}  // namespace apace::rt

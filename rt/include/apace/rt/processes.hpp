#pragma once
// The bodies of the real-time processes, each a node on the runner (node_runner.hpp); apps/
// mains parse the command line and call these.
// Each returns the process exit status (0 clean stop, 1 runtime failure, 2 bad config).
#include <memory>

#include "apace/rt/clocked_loop.hpp"
#include "apace/rt/node.hpp"
#include "apace/rt/process_common.hpp"
#include "apace/rt/setpoint_sink.hpp"

namespace apace {
class LibraryCallProbe;  // modules/vio
}

namespace apace::rt {

int run_vio(const CommonOptions& options);       // apace-vio (library apace_rt_vio: needs OpenCV)
int run_planner(const CommonOptions& options);   // apace-planner
// apace-setpoint. With setpoint.link.kind other than none, make_sink builds the autopilot
// link (drivers/, passed in by the main); without a factory such a config is an error.
int run_setpoint(const CommonOptions& options, const SetpointSinkFactory& make_sink = {});

// The nodes themselves (node.hpp), for tests that run one in-process on run_node.
// library_probe: told of every OpenCV call of the visual odometry (VisualOdometrySource).
std::unique_ptr<Node> make_vio_node(LibraryCallProbe* library_probe = nullptr);
std::unique_ptr<Node> make_planner_node();
std::unique_ptr<Node> make_setpoint_node(SetpointSinkFactory make_sink = {});

}  // namespace apace::rt

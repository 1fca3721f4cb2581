#pragma once
// apace-record's node (rt/node_runner.hpp): the Recorder (recorder.hpp) on the runner's loop,
// woken by data on any logged topic and at the latest every 50 ms; at the end the last
// samples are taken and the file is closed with its summary. Monotonic only, and not
// real-time (the MCAP writer allocates and writes files).
#include "apace/hil/recorder.hpp"
#include "apace/rt/process_common.hpp"

namespace apace::hil {

// Exit 0 when the file was closed with its summary, 1 on a recording error, 2 for a bad config.
int run_record(const rt::CommonOptions& options, const RecorderOptions& recorder);

}  // namespace apace::hil

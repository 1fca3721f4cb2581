#pragma once
// What every real-time process does the same way: structured log lines, stop signals,
// choosing the transport (probing RouDi first), applying its schedule entry, publishing
// loop status and writing its histograms at shutdown.
#include <atomic>
#include <cstdint>
#include <string>
#include <string_view>

#include "apace/rt/dds.hpp"
#include "apace/rt/messages.hpp"
#include "apace/rt/periodic_loop.hpp"
#include "apace/rt/process_config.hpp"
#include "apace/rt/rt_log.hpp"

namespace apace::rt {

// log_line and LogLine ("apace-setpoint level=warn msg=...") are in rt_log.hpp: a message
// built with std::string allocates at the call site, LogLine does not.

// True, after one error line naming the failure, when a start-up result holds an error:
// `if (log_failure(kName, cfg)) return 2;`.
template <class R>
bool log_failure(std::string_view process, const R& result) {
  if (result) return false;
  log_line(process, "error", result.error().message);
  return true;
}

// SIGINT/SIGTERM set the returned flag (async-signal-safe); SIGPIPE is ignored.
const std::atomic<bool>& install_stop_signals();

// Overrides from the command line that every process takes.
struct CommonOptions {
  std::string config_path;
  int domain_override = -1;   // --domain N
  bool shm_override = false;  // --shm
  double duration_s = 0.0;    // --duration S: stop after S seconds (0: until a signal)
  std::string log_dir;        // --log-dir DIR
};

// Applies the overrides; returns the participant on the chosen transport (one warning line
// when SHM was requested but RouDi is absent).
struct Transport {
  Participant participant;
  bool shared_memory = false;
};
Result<Transport> open_transport(std::string_view process, const ProcessConfig& config);

// Loads config + overrides.
Result<ProcessConfig> load_with_overrides(const CommonOptions& options);

// Loads config.schedule (if any) and applies the entry process/thread; logs refused
// settings once.
void apply_schedule_entry(std::string_view process, std::string_view thread, const ProcessConfig& config);

// Fills a loop status sample (no allocation).
void fill_loop_status(msg::LoopStatus& out, std::string_view process, std::string_view loop, std::uint64_t seq,
                      std::uint64_t now_ns, const PeriodicLoop& l, std::uint64_t dropped,
                      const WriteCounters& writes) noexcept;
void fill_loop_status(msg::LoopStatus& out, std::string_view process, std::string_view loop, std::uint64_t seq,
                      std::uint64_t now_ns, std::int64_t period_ns, const LoopStats& stats, std::uint64_t dropped,
                      const WriteCounters& writes) noexcept;

// Writes DIR/<process>-<loop>-histograms.json; returns the path written (or an error).
Result<std::string> write_histograms(const std::string& dir, std::string_view process, std::string_view loop,
                                     const LoopStats& stats, const std::string& extra_json = "");

// The first error among start-up results (Result<T>s), or success.
template <class... R>
Status first_error(const R&... results) {
  Status s;
  ((s.has_value() && !results ? (void)(s = Unexpected<Error>{results.error()}) : (void)0), ...);
  return s;
}

// Seconds to stop after (options.duration_s) as an absolute monotonic time, 0: never.
std::uint64_t stop_time_ns(double duration_s) noexcept;

}  // namespace apace::rt

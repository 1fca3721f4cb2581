#include "apace/rt/process_common.hpp"

#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "apace/rt/schedule.hpp"
#include "apace/rt/shm_probe.hpp"

namespace apace::rt {

namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_stop_signal(int) { g_stop.store(true); }
}  // namespace

const std::atomic<bool>& install_stop_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
  return g_stop;
}

Result<ProcessConfig> load_with_overrides(const CommonOptions& options) {
  auto cfg = load_process_config(options.config_path);
  if (!cfg) return cfg;
  if (options.domain_override >= 0) cfg->dds.domain_id = static_cast<std::uint32_t>(options.domain_override);
  if (options.shm_override) cfg->dds.shared_memory = true;
  if (!options.log_dir.empty()) cfg->log_dir = options.log_dir;
  return cfg;
}

Result<Transport> open_transport(std::string_view process, const ProcessConfig& config) {
  if (config.clock.source == "lockstep") {
    // Before any writer or reader exists: every profile reliable + transient local (qos.hpp).
    set_lockstep_qos(true);
    log_line(process, "info", "clock=lockstep: stepped on rt/apace/clock, every topic reliable, timeout " +
                                  std::to_string(config.clock.timeout_s) + " s");
  }
  const RoudiProbe probe = config.dds.shared_memory ? probe_roudi() : RoudiProbe{};
  const TransportChoice choice =
      choose_transport(config.dds.shared_memory, config.dds.udp_config, config.dds.shm_config, probe);
  if (!choice.warning.empty()) log_line(process, "warn", choice.warning);
  auto p = Participant::create({config.dds.domain_id, choice.config_file});
  if (!p) return Unexpected<Error>{p.error()};
  log_line(process, "info",
           std::string("transport=") + (choice.shared_memory ? "shm" : "udp") + " domain=" +
               std::to_string(config.dds.domain_id) + " config=" + choice.config_file);
  return Transport{std::move(*p), choice.shared_memory};
}

void apply_schedule_entry(std::string_view process, std::string_view thread, const ProcessConfig& config) {
  if (config.schedule.empty()) return;
  auto s = load_schedule(config.schedule);
  if (!s) {
    log_line(process, "warn", "schedule not applied: " + s.error().message);
    return;
  }
  const ThreadSchedule* entry = s->find(std::string(process), std::string(thread));
  if (!entry) {
    log_line(process, "warn", "no schedule entry for " + std::string(process) + "/" + std::string(thread));
    return;
  }
  const ScheduleReport r = apply_schedule(*s, *entry);
  for (const auto& refused : r.refused) log_line(process, "warn", "real-time setting refused, continuing: " + refused);
  std::string applied;
  for (const auto& a : r.applied) applied += (applied.empty() ? "" : ", ") + a;
  if (!applied.empty()) log_line(process, "info", "schedule applied: " + applied);
}

void fill_loop_status(msg::LoopStatus& out, std::string_view process, std::string_view loop, std::uint64_t seq,
                      std::uint64_t now_ns, const PeriodicLoop& l, std::uint64_t dropped,
                      const WriteCounters& writes) noexcept {
  fill_loop_status(out, process, loop, seq, now_ns, l.period_ns(), l.stats(), dropped, writes);
}

void fill_loop_status(msg::LoopStatus& out, std::string_view process, std::string_view loop, std::uint64_t seq,
                      std::uint64_t now_ns, std::int64_t period_ns, const LoopStats& s, std::uint64_t dropped,
                      const WriteCounters& writes) noexcept {
  stamp(out.header, msg::kFrameMapEnu, seq, now_ns);
  std::memset(out.process, 0, sizeof out.process);
  std::memset(out.loop, 0, sizeof out.loop);
  std::memcpy(out.process, process.data(), std::min(process.size(), sizeof out.process - 1));
  std::memcpy(out.loop, loop.data(), std::min(loop.size(), sizeof out.loop - 1));
  out.period_ns = static_cast<std::uint64_t>(period_ns);
  out.iterations = s.iterations;
  out.overruns = s.overruns;
  out.dropped_messages = dropped;
  out.loaned_writes = writes.loaned;
  out.copied_writes = writes.copied;
  out.max_lateness_ns = static_cast<std::uint64_t>(s.lateness.max_ns());
  out.max_work_ns = static_cast<std::uint64_t>(s.work.max_ns());
  for (int i = 0; i < LatencyHistogram::kBuckets && i < static_cast<int>(msg::kHistogramBuckets); ++i) {
    out.lateness_hist[i] = s.lateness.buckets()[static_cast<std::size_t>(i)];
    out.work_hist[i] = s.work.buckets()[static_cast<std::size_t>(i)];
  }
}

Result<std::string> write_histograms(const std::string& dir, std::string_view process, std::string_view loop,
                                     const LoopStats& stats, const std::string& extra_json) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return make_error(ErrorCode::kIoError, "cannot create " + dir + ": " + ec.message());
  const std::string path = (std::filesystem::path(dir) / (std::string(process) + "-" + std::string(loop) +
                                                           "-histograms.json")).string();
  std::ofstream f(path);
  f << "{\"process\":\"" << process << "\",\"loop\":\"" << loop << "\",\"iterations\":" << stats.iterations
    << ",\"overruns\":" << stats.overruns << ",\"skipped\":" << stats.skipped
    << ",\"data_wakeups\":" << stats.data_wakeups << ",\"wakeup_lateness\":" << stats.lateness.to_json() << ",\"work_time\":" << stats.work.to_json();
  if (!extra_json.empty()) f << "," << extra_json;
  f << "}\n";
  if (!f) return make_error(ErrorCode::kIoError, "cannot write " + path);
  return path;
}

std::uint64_t stop_time_ns(double duration_s) noexcept {
  if (!(duration_s > 0)) return 0;
  return monotonic_ns() + static_cast<std::uint64_t>(duration_s * 1e9);
}

}  // namespace apace::rt

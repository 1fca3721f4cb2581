// apace-setpoint: a periodic loop (setpoint.rate_hz) that takes the latest valid trajectory
// and odometry without waiting for them, samples the trajectory at the current time and
// publishes the setpoint (SetpointGenerator holds on stale or bad input).
#include <sstream>

#include "apace/rt/processes.hpp"
#include "apace/rt/setpoint_generator.hpp"

namespace apace::rt {

int run_setpoint(const CommonOptions& options) {
  constexpr std::string_view kName = "apace-setpoint";
  auto cfg = load_with_overrides(options);
  if (!cfg) {
    log_line(kName, "error", cfg.error().message);
    return 2;
  }
  const auto& stop = install_stop_signals();
  auto transport = open_transport(kName, *cfg);
  if (!transport) {
    log_line(kName, "error", transport.error().message);
    return 1;
  }
  const Participant& pp = transport->participant;
  auto traj_topic = Topic<msg::Trajectory>::create(pp);
  auto odom_topic = Topic<msg::Odometry>::create(pp);
  auto sp_topic = Topic<msg::Setpoint>::create(pp);
  auto status_topic = Topic<msg::LoopStatus>::create(pp);
  if (!traj_topic || !odom_topic || !sp_topic || !status_topic) {
    log_line(kName, "error", "topic creation failed");
    return 1;
  }
  auto traj_reader = Reader<msg::Trajectory>::create(pp, *traj_topic);
  auto odom_reader = Reader<msg::Odometry>::create(pp, *odom_topic);
  auto sp_writer = Writer<msg::Setpoint>::create(pp, *sp_topic);
  auto status_writer = Writer<msg::LoopStatus>::create(pp, *status_topic);
  if (const Status s = first_error(traj_reader, odom_reader, sp_writer, status_writer); !s) {
    log_line(kName, "error", s.error().message);
    return 1;
  }

  SetpointLimits limits;
  limits.max_trajectory_age_ns = static_cast<std::int64_t>(cfg->setpoint.max_trajectory_age_s * 1e9);
  limits.max_odometry_age_ns = static_cast<std::int64_t>(cfg->setpoint.max_odometry_age_s * 1e9);
  limits.max_jump_m = cfg->setpoint.max_jump_m;
  SetpointGenerator generator(limits);
  msg::Trajectory traj{};
  msg::Odometry odom{};
  msg::Setpoint sp{};
  msg::LoopStatus status{};
  ReceiveCounters traj_rx, odom_rx;
  std::uint64_t dds_errors = 0, status_seq = 0;

  apply_schedule_entry(kName, "loop", *cfg);
  PeriodicLoop loop(static_cast<std::int64_t>(1e9 / cfg->setpoint.rate_hz));
  const std::uint64_t status_period_ns = static_cast<std::uint64_t>(cfg->status_period_s * 1e9);
  const std::uint64_t end_ns = stop_time_ns(options.duration_s);
  std::uint64_t next_status_ns = monotonic_ns() + status_period_ns;
  std::atomic<bool> done{false};
  log_line(kName, "info", "running at " + std::to_string(cfg->setpoint.rate_hz) + " Hz");

  auto body = [&](std::uint64_t now_ns) noexcept {
    if (stop.load(std::memory_order_relaxed) || (end_ns != 0 && now_ns >= end_ns)) {
      done.store(true, std::memory_order_relaxed);
      return;
    }
    auto t = take_latest_valid(*traj_reader, traj, traj_rx);
    if (!t) ++dds_errors;
    else if (*t) generator.set_trajectory(traj);
    auto o = take_latest_valid(*odom_reader, odom, odom_rx);
    if (!o) ++dds_errors;
    else if (*o) generator.set_odometry(odom);
    if (generator.step(now_ns, sp)) {
      if (!sp_writer->publish([&](msg::Setpoint& out) noexcept { out = sp; })) ++dds_errors;
    }
    if (now_ns >= next_status_ns) {
      next_status_ns += status_period_ns;
      fill_loop_status(status, kName, "loop", ++status_seq, now_ns, loop, traj_rx.rejected() + odom_rx.rejected(),
                       sp_writer->counters());
      if (!status_writer->write(status)) ++dds_errors;
    }
  };
  // The loop checks `done` (set inside the body) as its stop flag.
  auto r = loop.run(body, done);
  if (!r) log_line(kName, "error", r.error().text());

  const SetpointCounters& c = generator.counters();
  std::ostringstream extra;
  extra << "\"setpoints\":{\"tracking\":" << c.tracking << ",\"held_stale\":" << c.held_stale
        << ",\"held_jump\":" << c.held_jump << ",\"held_nonfinite\":" << c.held_nonfinite << ",\"idle\":" << c.idle
        << "},\"received\":{\"trajectory\":" << traj_rx.accepted << ",\"odometry\":" << odom_rx.accepted
        << "},\"dropped\":{\"wrong_version\":" << traj_rx.rejected_version + odom_rx.rejected_version
        << ",\"invalid\":" << traj_rx.rejected_invalid + odom_rx.rejected_invalid << "},\"writes\":{\"loaned\":"
        << sp_writer->counters().loaned << ",\"copied\":" << sp_writer->counters().copied
        << "},\"dds_errors\":" << dds_errors;
  auto path = write_histograms(cfg->log_dir, kName, "loop", loop.stats(), extra.str());
  if (path)
    log_line(kName, "info", "histograms: " + *path);
  else
    log_line(kName, "warn", path.error().message);
  log_line(kName, "info", "stopped: " + extra.str());
  return r ? 0 : 1;
}

}  // namespace apace::rt

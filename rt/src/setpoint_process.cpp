// apace-setpoint: a periodic loop (setpoint.rate_hz) that takes the latest valid trajectory
// and odometry without waiting for them, samples the trajectory at the current time and
// publishes the setpoint (SetpointGenerator holds on stale or bad input). With
// setpoint.link configured, every setpoint also goes to the autopilot link (a SetpointSink
// built by the main's factory) and the link's view of the autopilot goes out on
// rt/apace/autopilot/status; link state changes are logged as they happen.
#include <sstream>

#include "apace/guidance/setpoint_generator.hpp"
#include "apace/rt/guidance_messages.hpp"
#include "apace/rt/processes.hpp"

namespace apace::rt {

int run_setpoint(const CommonOptions& options, const SetpointSinkFactory& make_sink) {
  constexpr std::string_view kName = "apace-setpoint";
  const LogDrain log_drain;  // log lines leave from its thread (rt_log.hpp)
  // First: a SIGTERM during a long start-up (world build, renderer) ends the process cleanly.
  const auto& stop = install_stop_signals();
  auto cfg = load_with_overrides(options);
  if (log_failure(kName, cfg)) return 2;
  auto transport = open_transport(kName, *cfg);
  if (log_failure(kName, transport)) return 1;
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
  if (log_failure(kName, first_error(traj_reader, odom_reader, sp_writer, status_writer))) return 1;

  const LinkSettings& link_cfg = cfg->setpoint.link;
  if (cfg->clock.source == "lockstep" && link_cfg.kind != "none") {
    log_line(kName, "error", "clock.source lockstep needs setpoint.link.kind none (an autopilot runs on its own clock)");
    return 2;
  }
  std::unique_ptr<SetpointSink> sink;
  if (link_cfg.kind != "none") {
    if (!make_sink) {
      log_line(kName, "error", "setpoint.link.kind " + link_cfg.kind + ": this build has no autopilot links");
      return 2;
    }
    auto s = make_sink(link_cfg, pp);
    if (!s) {
      log_line(kName, "error", "setpoint.link (" + link_cfg.kind + "): " + s.error().message);
      return 1;
    }
    sink = std::move(*s);
    log_line(kName, "info", "autopilot link: " + link_cfg.kind);
  }
  auto ap_topic = Topic<msg::AutopilotStatus>::create(pp);
  if (log_failure(kName, ap_topic)) return 1;
  auto ap_writer = Writer<msg::AutopilotStatus>::create(pp, *ap_topic);
  if (log_failure(kName, ap_writer)) return 1;

  guidance::SetpointLimits limits;
  limits.max_trajectory_age_ns = static_cast<std::int64_t>(cfg->setpoint.max_trajectory_age_s * 1e9);
  limits.max_odometry_age_ns = static_cast<std::int64_t>(cfg->setpoint.max_odometry_age_s * 1e9);
  limits.max_jump_m = cfg->setpoint.max_jump_m;
  limits.rejoin_speed_mps = cfg->setpoint.rejoin_speed_mps;
  limits.max_rejoin_distance_m = cfg->setpoint.max_rejoin_distance_m;
  limits.hold_deceleration_mps2 = cfg->setpoint.hold_deceleration_mps2;
  guidance::SetpointGenerator generator(limits);
  guidance::Setpoint next{};
  msg::Trajectory traj{};
  msg::Odometry odom{};
  msg::Setpoint sp{};
  msg::LoopStatus status{};
  ReceiveCounters traj_rx, odom_rx;
  std::uint64_t dds_errors = 0, status_seq = 0, sp_seq = 0;
  msg::AutopilotStatus ap{}, ap_prev{};
  ap_prev.link_state = static_cast<std::uint8_t>(msg::AutopilotLinkState::kWaiting);
  std::uint64_t ap_seq = 0, link_refused = 0;

  auto loop_r = ClockedLoop::create(pp, kName, static_cast<std::int64_t>(1e9 / cfg->setpoint.rate_hz), cfg->clock, stop);
  if (log_failure(kName, loop_r)) return 1;
  ClockedLoop& loop = *loop_r;
  if (log_failure(kName, first_error(loop.gate_input(msg::ClockTopic::kTrajectory, *traj_reader),
                                     loop.gate_input(msg::ClockTopic::kOdometry, *odom_reader))))
    return 1;
  loop.report_output(msg::ClockTopic::kSetpoint, [&] { return sp.header.seq; });
  loop.report_output(msg::ClockTopic::kAutopilotStatus, [&] { return ap_seq; });
  apply_schedule_entry(kName, "loop", *cfg);
  const std::uint64_t status_period_ns = static_cast<std::uint64_t>(cfg->status_period_s * 1e9);
  const std::uint64_t end_ns = loop.stop_time_ns(options.duration_s);
  std::uint64_t next_status_ns = loop.now_ns() + status_period_ns;
  const std::uint64_t ap_period_ns = static_cast<std::uint64_t>(1e9 / link_cfg.status_rate_hz);
  std::uint64_t next_ap_ns = loop.now_ns();
  std::atomic<bool> done{false};
  log_line(kName, "info", "running at " + std::to_string(cfg->setpoint.rate_hz) + " Hz");

  auto body = [&](std::uint64_t now_ns) noexcept {
    if (stop.load(std::memory_order_relaxed) || (end_ns != 0 && now_ns >= end_ns)) {
      done.store(true, std::memory_order_relaxed);
      return;
    }
    auto t = take_latest_valid(*traj_reader, traj, traj_rx);
    if (!t) ++dds_errors;
    else if (*t) generator.set_trajectory(view_of(traj));
    auto o = take_latest_valid(*odom_reader, odom, odom_rx);
    if (!o) ++dds_errors;
    else if (*o) generator.set_vehicle_state(vehicle_state_of(odom));
    if (sink) sink->poll(now_ns);
    if (generator.step(now_ns, next)) {
      to_message(next, ++sp_seq, now_ns, sp);
      if (!sp_writer->publish([&](msg::Setpoint& out) noexcept { out = sp; })) ++dds_errors;
      if (sink && !sink->send(sp, now_ns)) ++link_refused;
    }
    if (sink && now_ns >= next_ap_ns) {
      next_ap_ns += ap_period_ns;
      if (next_ap_ns <= now_ns) next_ap_ns = now_ns + ap_period_ns;
      sink->status(now_ns, ap);
      stamp(ap.header, msg::kFrameMapEnu, ++ap_seq, now_ns);
      if (!ap_writer->write(ap)) ++dds_errors;
      if (ap.link_state != ap_prev.link_state) {
        // A status change: one line, formatted in place (no allocation).
        const bool bad = ap.link_state >= static_cast<std::uint8_t>(msg::AutopilotLinkState::kStale);
        LogLine line(kName, bad ? LogLevel::kWarn : LogLevel::kInfo);
        line.commit(describe_link_change(ap_prev, ap, line.tail(), line.room()));
      }
      ap_prev = ap;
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
  if (!loop.failure().empty()) log_line(kName, "error", loop.failure());

  const guidance::SetpointCounters& c = generator.counters();
  std::ostringstream extra;
  extra << "\"setpoints\":{\"tracking\":" << c.tracking << ",\"rejoining\":" << c.rejoining
        << ",\"rejoins\":" << c.rejoins << ",\"held_stale\":" << c.held_stale
        << ",\"held_jump\":" << c.held_jump << ",\"held_nonfinite\":" << c.held_nonfinite << ",\"idle\":" << c.idle
        << "},\"received\":{\"trajectory\":" << traj_rx.accepted << ",\"odometry\":" << odom_rx.accepted
        << "},\"dropped\":{\"wrong_version\":" << traj_rx.rejected_version + odom_rx.rejected_version
        << ",\"invalid\":" << traj_rx.rejected_invalid + odom_rx.rejected_invalid << "},\"writes\":{\"loaned\":"
        << sp_writer->counters().loaned << ",\"copied\":" << sp_writer->counters().copied
        << "},\"dds_errors\":" << dds_errors;
  if (sink) {
    sink->status(loop.now_ns(), ap);
    extra << ",\"link\":{\"kind\":\"" << link_cfg.kind << "\",\"state\":" << static_cast<int>(ap.link_state)
          << ",\"setpoints_sent\":" << ap.setpoints_sent << ",\"send_failures\":" << ap.send_failures
          << ",\"refused\":" << link_refused << ",\"malformed\":" << ap.malformed << "}";
  }
  auto path = write_histograms(cfg->log_dir, kName, "loop", loop.stats(), extra.str());
  if (path)
    log_line(kName, "info", "histograms: " + *path);
  else
    log_line(kName, "warn", path.error().message);
  log_line(kName, "info", "stopped: " + extra.str());
  return r && loop.failure().empty() ? 0 : 1;
}

}  // namespace apace::rt

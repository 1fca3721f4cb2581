// apace-setpoint: a periodic loop (setpoint.rate_hz) that takes the latest valid trajectory
// and odometry without waiting for them, samples the trajectory at the current time and
// publishes the setpoint (SetpointGenerator holds on stale or bad input). With
// setpoint.link configured, every setpoint also goes to the autopilot link (a SetpointSink
// built by the main's factory) and the link's view of the autopilot goes out on
// rt/apace/autopilot/status; link state changes are logged as they happen.
#include <optional>

#include "apace/guidance/setpoint_generator.hpp"
#include "apace/rt/guidance_messages.hpp"
#include "apace/rt/node_runner.hpp"
#include "apace/rt/processes.hpp"

namespace apace::rt {

namespace {
constexpr std::string_view kName = "apace-setpoint";

guidance::SetpointLimits limits_of(const SetpointSettings& s) noexcept {
  guidance::SetpointLimits limits;
  limits.max_trajectory_age_ns = static_cast<std::int64_t>(s.max_trajectory_age_s * 1e9);
  limits.max_odometry_age_ns = static_cast<std::int64_t>(s.max_odometry_age_s * 1e9);
  limits.max_jump_m = s.max_jump_m;
  limits.rejoin_speed_mps = s.rejoin_speed_mps;
  limits.max_rejoin_distance_m = s.max_rejoin_distance_m;
  limits.hold_deceleration_mps2 = s.hold_deceleration_mps2;
  return limits;
}

class SetpointNode final : public Node {
 public:
  explicit SetpointNode(SetpointSinkFactory make_sink) : make_sink_(std::move(make_sink)) {}

  StartStatus configure(NodeContext& ctx) override {
    const ProcessConfig& cfg = ctx.config();
    link_ = cfg.setpoint.link;
    if (auto s = open_link(cfg, ctx.participant()); !s) return s;
    auto traj = ctx.subscribe<msg::Trajectory>();
    auto odom = ctx.subscribe<msg::Odometry>();
    auto sp = ctx.advertise<msg::Setpoint>();
    auto ap = ctx.advertise<msg::AutopilotStatus>();
    if (auto s = first_error(traj, odom, sp, ap); !s) return cannot_start(s.error().message);
    traj_.emplace(std::move(*traj)), odom_.emplace(std::move(*odom));
    sp_pub_.emplace(std::move(*sp)), ap_pub_.emplace(std::move(*ap));
    generator_.emplace(limits_of(cfg.setpoint));
    ap_prev_.link_state = static_cast<std::uint8_t>(msg::AutopilotLinkState::kWaiting);
    ap_period_ns_ = static_cast<std::uint64_t>(1e9 / link_.status_rate_hz);
    ctx.set_period_ns(static_cast<std::int64_t>(1e9 / cfg.setpoint.rate_hz));
    log_line(kName, "info", "running at " + std::to_string(cfg.setpoint.rate_hz) + " Hz");
    return {};
  }

  Status bind(ClockedLoop& loop) override {
    loop.report_output(msg::ClockTopic::kSetpoint, [this] { return sp_.header.seq; });
    loop.report_output(msg::ClockTopic::kAutopilotStatus, [this] { return ap_seq_; });
    next_ap_ns_ = loop.now_ns();
    return first_error(loop.gate_input(msg::ClockTopic::kTrajectory, traj_->reader()),
                       loop.gate_input(msg::ClockTopic::kOdometry, odom_->reader()));
  }

  StepResult step(std::uint64_t now_ns) noexcept override {
    if (traj_->update()) generator_->set_trajectory(view_of(traj_->get()));
    if (odom_->update()) generator_->set_vehicle_state(vehicle_state_of(odom_->get()));
    if (sink_) sink_->poll(now_ns);
    if (generator_->step(now_ns, next_)) {
      to_message(next_, ++sp_seq_, now_ns, sp_);
      sp_pub_->publish([&](msg::Setpoint& out) noexcept { out = sp_; });
      if (sink_ && !sink_->send(sp_, now_ns)) ++link_refused_;
    }
    if (sink_ && now_ns >= next_ap_ns_) report_link(now_ns);
    return StepResult::kContinue;
  }

  std::uint64_t dropped_messages() const noexcept override {
    return traj_->counters().rejected() + odom_->counters().rejected();
  }
  WriteCounters main_writes() const noexcept override { return sp_pub_->counters(); }

  void summarize(std::ostream& json) const override {
    const guidance::SetpointCounters& c = generator_->counters();
    const ReceiveCounters &t = traj_->counters(), &o = odom_->counters();
    json << "\"setpoints\":{\"tracking\":" << c.tracking << ",\"rejoining\":" << c.rejoining
         << ",\"rejoins\":" << c.rejoins << ",\"held_stale\":" << c.held_stale << ",\"held_jump\":" << c.held_jump
         << ",\"held_nonfinite\":" << c.held_nonfinite << ",\"idle\":" << c.idle
         << "},\"received\":{\"trajectory\":" << t.accepted << ",\"odometry\":" << o.accepted
         << "},\"dropped\":{\"wrong_version\":" << t.rejected_version + o.rejected_version
         << ",\"invalid\":" << t.rejected_invalid + o.rejected_invalid << "},\"writes\":{\"loaned\":"
         << sp_pub_->counters().loaned << ",\"copied\":" << sp_pub_->counters().copied << "}";
    if (!sink_) return;
    msg::AutopilotStatus ap{};
    sink_->status(monotonic_ns(), ap);
    json << ",\"link\":{\"kind\":\"" << link_.kind << "\",\"state\":" << static_cast<int>(ap.link_state)
         << ",\"setpoints_sent\":" << ap.setpoints_sent << ",\"send_failures\":" << ap.send_failures
         << ",\"refused\":" << link_refused_ << ",\"malformed\":" << ap.malformed << "}";
  }

 private:
  StartStatus open_link(const ProcessConfig& cfg, const Participant& pp) {
    if (cfg.clock.source == "lockstep" && link_.kind != "none")
      return bad_config("clock.source lockstep needs setpoint.link.kind none (an autopilot runs on its own clock)");
    if (link_.kind == "none") return {};
    if (!make_sink_) return bad_config("setpoint.link.kind " + link_.kind + ": this build has no autopilot links");
    auto s = make_sink_(link_, pp);
    if (!s) return cannot_start("setpoint.link (" + link_.kind + "): " + s.error().message);
    sink_ = std::move(*s);
    log_line(kName, "info", "autopilot link: " + link_.kind);
    return {};
  }

  // The link's view of the autopilot at link.status_rate_hz; a state change is one line,
  // formatted in place (no allocation).
  void report_link(std::uint64_t now_ns) noexcept {
    next_ap_ns_ += ap_period_ns_;
    if (next_ap_ns_ <= now_ns) next_ap_ns_ = now_ns + ap_period_ns_;
    sink_->status(now_ns, ap_);
    stamp(ap_.header, msg::kFrameMapEnu, ++ap_seq_, now_ns);
    ap_pub_->write(ap_);
    if (ap_.link_state != ap_prev_.link_state) {
      const bool bad = ap_.link_state >= static_cast<std::uint8_t>(msg::AutopilotLinkState::kStale);
      LogLine line(kName, bad ? LogLevel::kWarn : LogLevel::kInfo);
      line.commit(describe_link_change(ap_prev_, ap_, line.tail(), line.room()));
    }
    ap_prev_ = ap_;
  }

  SetpointSinkFactory make_sink_;
  LinkSettings link_;
  std::unique_ptr<SetpointSink> sink_;
  std::optional<Subscription<msg::Trajectory>> traj_;
  std::optional<Subscription<msg::Odometry>> odom_;
  std::optional<Publication<msg::Setpoint>> sp_pub_;
  std::optional<Publication<msg::AutopilotStatus>> ap_pub_;
  std::optional<guidance::SetpointGenerator> generator_;
  guidance::Setpoint next_{};
  msg::Setpoint sp_{};
  msg::AutopilotStatus ap_{}, ap_prev_{};
  std::uint64_t sp_seq_ = 0, ap_seq_ = 0, link_refused_ = 0, ap_period_ns_ = 0, next_ap_ns_ = 0;
};
}  // namespace

std::unique_ptr<Node> make_setpoint_node(SetpointSinkFactory make_sink) { return std::make_unique<SetpointNode>(std::move(make_sink)); }

int run_setpoint(const CommonOptions& options, const SetpointSinkFactory& make_sink) {
  return run_node(kName, options, [&] { return make_setpoint_node(make_sink); });
}

}  // namespace apace::rt

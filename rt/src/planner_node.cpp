// apace-planner: loads the scenario (map + feature cloud) once, keeps the latest odometry
// and goal, and replans every planner.replan_period_s and whenever the goal changes. A plan
// starts from the current trajectory's state at now + expected_latency_s (so consecutive
// trajectories join), shifted by the deviation when the odometry is too far from it
// (guidance/plan_start.hpp), or from the odometry when there is no current trajectory. Every
// plan runs under the planner's deadline (0.25 s); a failed plan keeps the last valid
// trajectory (re-sent with a fresh stamp).
// The flight state machine (guidance/flight_state.hpp; when to plan: plan_decision.hpp) runs
// here on the goal commands, the estimator state (odometry), the planner's own results and the
// autopilot inputs (flight.autopilot_link: none = connected); it gates planning: fly-to goals
// are planned in offboard / tracking (and in hold for a new goal with a tracking estimator),
// hold and land publish a hold trajectory. Every transition is logged and published on
// rt/apace/flight_state (also once a second).
#include <optional>

#include "apace/guidance/flight_state.hpp"
#include "apace/guidance/plan_decision.hpp"
#include "apace/guidance/plan_start.hpp"
#include "apace/guidance/trajectory_sampler.hpp"
#include "apace/planner/planner_config.hpp"
#include "apace/rt/autopilot_inputs.hpp"
#include "apace/rt/guidance_messages.hpp"
#include "apace/rt/node_runner.hpp"
#include "apace/rt/processes.hpp"
#include "apace/rt/tracing.hpp"
#include "apace/rt/trajectory_message.hpp"
#include "apace/scenario/scenario.hpp"

namespace apace::rt {

namespace {
using guidance::FlightState;
using guidance::GoalCommandInput;
using guidance::TransitionReason;
constexpr std::string_view kName = "apace-planner";
std::int64_t to_ns(double s) { return static_cast<std::int64_t>(s * 1e9); }

guidance::FlightLimits flight_limits_of(const FlightSettings& f) noexcept {
  guidance::FlightLimits limits;
  limits.link_timeout_ns = to_ns(f.link_timeout_s);
  limits.estimator_timeout_ns = to_ns(f.estimator_timeout_s);
  limits.planner_timeout_ns = to_ns(f.planner_timeout_s);
  limits.estimator_land_timeout_ns = to_ns(f.estimator_land_after_s);
  return limits;
}

const char* command_name(msg::GoalCommand c) noexcept {
  return c == msg::GoalCommand::kFlyTo ? "fly_to" : c == msg::GoalCommand::kHold ? "hold" : "land";
}

class PlannerNode final : public Node {
 public:
  StartStatus configure(NodeContext& ctx) override {
    const ProcessConfig& cfg = ctx.config();
    cfg_ = &cfg;
    if (auto s = make_planning(cfg); !s) return s;
    install_lttng_tracing();  // plan and stage boundaries as LTTng events, when built in
    if (auto s = open_topics(ctx); !s) return s;
    limits_ = flight_limits_of(cfg.flight);
    fsm_.emplace(limits_);
    link_configured_ = cfg.flight.autopilot_link != "none";
    replan_ns_ = static_cast<std::uint64_t>(cfg.planner.replan_period_s * 1e9);
    latency_ns_ = static_cast<std::uint64_t>(cfg.planner.expected_latency_s * 1e9);
    ctx.set_period_ns(20'000'000);  // polls inputs at 50 Hz; planning runs inside the step
    ctx.set_loop_name("plan");
    log_line(kName, "info", "planner=" + cfg.planner.method + " scenario=" + cfg.scenario +
                                " deadline_s=" + std::to_string(planner_config_.deadline_s));
    log_line(kName, "info", "flight state machine: autopilot_link=" + cfg.flight.autopilot_link +
                                (link_configured_ ? ""
                                                  : " (no link input: the autopilot counts as connected, armed, offboard)"));
    return {};
  }

  Status bind(ClockedLoop& loop) override {
    loop_ = &loop;
    loop.report_output(msg::ClockTopic::kTrajectory, [this] { return traj_seq_; });
    if (auto s = first_error(loop.gate_input(msg::ClockTopic::kGoal, goal_->reader()),
                             loop.gate_input(msg::ClockTopic::kOdometry, odom_->reader()));
        !s)
      return s;
    // autopilot_status: the autopilot inputs come from rt/apace/autopilot/status (apace-setpoint's
    // link). Its last_heard_ns stops moving when the link or apace-setpoint goes away, so the
    // link timeout applies either way.
    if (link_configured_) return loop.gate_input(msg::ClockTopic::kAutopilotStatus, autopilot_->reader());
    return {};
  }

  StepResult step(std::uint64_t now_ns) noexcept override {
    goal_->update();
    odom_->update();
    update_flight_state(now_ns);
    if (goal_->received() && odom_->received()) plan_or_hold(now_ns);
    return StepResult::kContinue;
  }

  std::uint64_t dropped_messages() const noexcept override {
    return goal_->counters().rejected() + odom_->counters().rejected();
  }
  WriteCounters main_writes() const noexcept override { return traj_pub_->counters(); }

  void summarize(std::ostream& json) const override {
    json << "\"plans\":" << pstatus_.plans << ",\"failures\":" << pstatus_.failures
         << ",\"deadline_misses\":" << pstatus_.deadline_misses << ",\"dropped\":{\"goal\":"
         << goal_->counters().rejected() << ",\"odometry\":" << odom_->counters().rejected() << "}";
  }

 private:
  StartStatus make_planning(const ProcessConfig& cfg) {
    auto scenario = load_scenario(cfg.scenario);
    if (!scenario) return bad_config(scenario.error().message);
    if (!cfg.planner.planner_config.empty()) {
      auto pc = load_planner_config(cfg.planner.planner_config);
      if (!pc) return bad_config(pc.error().message);
      planner_config_ = *pc;
    }
    // Lock-step replay is bit-identical only without wall-time limits: iterations bound the plan.
    if (cfg.clock.source == "lockstep") planner_config_ = iteration_budgets_only(planner_config_);
    auto world = build_world(*scenario);
    if (!world) return bad_config(world.error().message);
    world_.emplace(std::move(*world));  // the planner keeps a reference: built in place, never moved
    auto planner = make_planner(cfg.planner.method, *world_, planner_config_);
    if (!planner) return bad_config(planner.error().message);
    planner_ = std::move(*planner);
    return {};
  }

  StartStatus open_topics(NodeContext& ctx) {
    auto goal = ctx.subscribe<msg::Goal>();
    auto odom = ctx.subscribe<msg::Odometry>();
    auto autopilot = ctx.subscribe<msg::AutopilotStatus>();
    auto traj = ctx.advertise<msg::Trajectory>();
    auto pstatus = ctx.advertise<msg::PlannerStatus>();
    auto flight = ctx.advertise<msg::FlightState>();
    if (auto s = first_error(goal, odom, autopilot, traj, pstatus, flight); !s) return cannot_start(s.error().message);
    goal_.emplace(std::move(*goal)), odom_.emplace(std::move(*odom)), autopilot_.emplace(std::move(*autopilot));
    traj_pub_.emplace(std::move(*traj)), pstatus_pub_.emplace(std::move(*pstatus)), flight_pub_.emplace(std::move(*flight));
    return {};
  }

  // Flight state machine: the inputs of this step, at most one transition.
  void update_flight_state(std::uint64_t now_ns) noexcept {
    if (!link_configured_) {
      fin_.autopilot_heartbeat_ns = now_ns;
      fin_.armed = fin_.offboard = true;
      fin_.landed = false;
    } else if (autopilot_->update()) {
      apply_autopilot_status(autopilot_->get(), fin_);
    }
    // The estimator counts as lost when no tracking odometry came for flight.estimator_timeout_s
    // (stale, or lost / initializing all that time): a single lost frame, after which the VO
    // re-initialises at once, does not stop a flight.
    const msg::Odometry& odom = odom_->get();
    if (odom_->received() && odom.estimator_state == static_cast<std::uint8_t>(msg::EstimatorState::kTracking))
      last_tracking_stamp_ns_ = std::max(last_tracking_stamp_ns_, odom.header.stamp_ns);
    const msg::Goal& goal = goal_->get();
    const bool have_goal = goal_->received();
    fin_.odometry_stamp_ns = last_tracking_stamp_ns_;
    fin_.estimator_tracking = last_tracking_stamp_ns_ != 0;
    fin_.trajectory_valid = have_goal && last_plan_ok_ && planned_goal_id_ == goal.goal_id &&
                            goal.command == static_cast<std::uint8_t>(msg::GoalCommand::kFlyTo);
    fin_.at_goal = at_goal_seen_;
    fin_.command = GoalCommandInput::kNone;
    if (have_goal && (goal.goal_id != fsm_goal_id_seen_ || goal.command != fsm_command_seen_)) {
      fsm_goal_id_seen_ = goal.goal_id;
      fsm_command_seen_ = goal.command;
      fin_.command = command_input(goal.command);
    }
    const guidance::Transition t = fsm_->update(fin_, now_ns);
    if (t.changed())
      on_transition(t, now_ns);
    else if (now_ns >= next_fstate_ns_)
      publish_flight_state(now_ns);
  }

  void on_transition(const guidance::Transition& t, std::uint64_t now_ns) noexcept {
    fstate_.previous_state = static_cast<std::uint8_t>(t.from);
    fstate_.reason = static_cast<std::uint8_t>(t.reason);
    fstate_.last_transition_ns = now_ns;
    const bool failsafe = t.reason == TransitionReason::kEstimatorLost || t.reason == TransitionReason::kLinkLost ||
                          t.reason == TransitionReason::kPlannerFailure;
    LogLine(kName, failsafe ? LogLevel::kWarn : LogLevel::kInfo)
        << "flight state " << state_name(t.from) << " -> " << state_name(t.to) << " (reason " << reason_name(t.reason)
        << ")";
    publish_flight_state(now_ns);
    // A goal that came before offboard (the state machine ignores it there) is taken now.
    if (t.to == FlightState::kOffboard) fsm_goal_id_seen_ = 0, fsm_command_seen_ = 255;
  }

  void publish_flight_state(std::uint64_t now_ns) noexcept {
    stamp(fstate_.header, msg::kFrameMapEnu, ++fstate_seq_, now_ns);
    fstate_.state = static_cast<std::uint8_t>(fsm_->state());
    fstate_.link_configured = link_configured_;
    fstate_.goal_id = goal_->received() ? goal_->get().goal_id : 0;
    fstate_.transitions = fsm_->transitions();
    flight_pub_->write(fstate_);
    next_fstate_ns_ = now_ns + 1'000'000'000ull;
  }

  guidance::PlanInputs plan_inputs(std::uint64_t now_ns) const noexcept {
    const msg::Goal& goal = goal_->get();
    guidance::PlanInputs pin;
    pin.state = fsm_->state();
    pin.goal_pending = fsm_->goal_pending();
    pin.estimator_ok = fin_.estimator_tracking &&
                       now_ns <= last_tracking_stamp_ns_ + static_cast<std::uint64_t>(limits_.estimator_timeout_ns);
    pin.command = command_input(goal.command);
    pin.goal_changed = goal.goal_id != goal_id_seen_ || goal.command != command_seen_;
    pin.hold_published = hold_published_;
    pin.hold_for = hold_for_;
    pin.replan_due = now_ns >= next_plan_ns_;
    return pin;
  }

  void plan_or_hold(std::uint64_t now_ns) noexcept {
    const msg::Goal& goal = goal_->get();
    const guidance::PlanInputs pin = plan_inputs(now_ns);
    const guidance::PlanTiming timing = guidance::plan_timing(pin);
    if (timing.acknowledge) {  // no trajectory in this state; the goal waits
      goal_id_seen_ = goal.goal_id;
      command_seen_ = goal.command;
      pstatus_.goal_id = goal.goal_id;
      publish_planner_status();
    }
    if (!timing.act) return;
    goal_id_seen_ = goal.goal_id;
    command_seen_ = goal.command;
    next_plan_ns_ = now_ns + replan_ns_;

    // Start state (plan_start.hpp): the current trajectory at t0, or shifted by the measured
    // deviation beyond max_start_deviation_m (a restart, which apace-setpoint rejoins).
    const std::uint64_t t0 = now_ns + latency_ns_;
    PlanRequest req;
    req.goal_m = Eigen::Vector3d(goal.position_m[0], goal.position_m[1], goal.position_m[2]);
    const guidance::TrajectoryView current_view = view_of(current_);
    const guidance::PlanStart start = guidance::plan_start(have_current_ ? &current_view : nullptr,
                                                           vehicle_state_of(odom_->get()), t0,
                                                           cfg_->planner.max_start_deviation_m, req);
    if (start.restart && !restart_logged_)  // once per stretch of restarts
      LogLine(kName, LogLevel::kWarn) << "start from the odometry: " << start.deviation_m
                                      << " m from the current trajectory (planner.max_start_deviation_m)";
    restart_logged_ = start.restart;

    ++pstatus_.plans;
    pstatus_.goal_id = goal.goal_id;
    const auto command = static_cast<msg::GoalCommand>(goal.command);
    const bool at_goal = guidance::at_goal(req, cfg_->planner.goal_tolerance_m);
    at_goal_seen_ = at_goal && command == msg::GoalCommand::kFlyTo;
    const guidance::PlanAction action = guidance::plan_action(pin, timing, at_goal, have_current_);
    if (action != guidance::PlanAction::kPlan) {
      // Hold / land states, hold / land commands and an arrived goal: stay where the start
      // state is, re-sent as a heartbeat (landing itself is the autopilot's, through the link).
      if (action == guidance::PlanAction::kNewHold) make_hold(req, t0, now_ns, pin.state, command, at_goal);
      pstatus_.last_status = 0;
      pstatus_.planning_time_s = 0.0;
      publish_current();
    } else {
      plan(req, t0, now_ns);
    }
    pstatus_.plan_id = plan_id_;
    publish_planner_status();
  }

  // Hold where the setpoints are now (the current trajectory at now), so the setpoint stream
  // does not jump; without a trajectory, at the start state (the odometry).
  void make_hold(const PlanRequest& req, std::uint64_t t0, std::uint64_t now_ns, FlightState fs,
                 msg::GoalCommand command, bool at_goal) noexcept {
    double p[3] = {req.start.position_m.x(), req.start.position_m.y(), req.start.position_m.z()};
    double yaw = req.start_yaw_rad;
    std::uint64_t hold_start_ns = t0;
    if (have_current_) {
      const guidance::TrajectorySample now_s = guidance::sample_trajectory(view_of(current_), now_ns);
      for (int d = 0; d < 3; ++d) p[d] = now_s.position_m[d];
      if (now_s.has_yaw) yaw = now_s.yaw_rad;
      hold_start_ns = now_ns;
    }
    hold_trajectory(p, yaw, hold_start_ns, ++plan_id_, goal_->get().goal_id, current_);
    have_current_ = true;
    hold_published_ = true;
    hold_for_ = fs;
    last_plan_ok_ = false;
    fin_.last_valid_trajectory_ns = now_ns;
    LogLine(kName, LogLevel::kInfo) << "holding (flight state " << state_name(fs) << ", command "
                                    << command_name(command) << (at_goal ? ", at goal" : "") << ")";
  }

  void plan(const PlanRequest& req, std::uint64_t t0, std::uint64_t now_ns) noexcept {
    const std::uint32_t goal_id = goal_->get().goal_id;
    PlanResult result = planner_->plan(req);
    pstatus_.planning_time_s = result.summary.planning_time_s;
    if (result.summary.planning_time_s > planner_config_.deadline_s) ++pstatus_.deadline_misses;
    Status converted = result.ok() ? to_message(result.trajectory, t0, plan_id_ + 1, goal_id, current_)
                                   : Status(make_error(result.summary.status, result.summary.message));
    if (result.ok() && converted) {
      ++plan_id_;
      have_current_ = true;
      hold_published_ = false;
      last_plan_ok_ = true;
      planned_goal_id_ = goal_id;
      fin_.last_valid_trajectory_ns = now_ns;
      pstatus_.last_status = 0;
      pstatus_.length_m = result.summary.metrics.length_m;
      pstatus_.duration_s = result.summary.metrics.duration_s;
      pstatus_.min_clearance_m = result.summary.metrics.min_clearance_m;
      pstatus_.max_speed_mps = result.summary.metrics.max_speed_mps;
      publish_current();
      last_logged_error_.clear();
      return;
    }
    ++pstatus_.failures;
    last_plan_ok_ = false;
    pstatus_.last_status = static_cast<std::uint8_t>(converted ? result.summary.status : converted.error().code);
    const std::string& why = converted ? result.summary.message : converted.error().message;
    if (why != last_logged_error_) {  // log a failure once until something else happens
      LogLine(kName, LogLevel::kWarn) << "plan failed (" << error_name(static_cast<ErrorCode>(pstatus_.last_status))
                                      << "): " << why << (have_current_ ? "; keeping the last trajectory" : "");
      last_logged_error_ = why;
    }
    if (have_current_) publish_current();  // the last valid one, fresh stamp
  }

  // Stamped when published (after planning), so its age at the setpoint is the transport's.
  void publish_current() noexcept {
    stamp(current_.header, msg::kFrameMapEnu, ++traj_seq_, loop_->now_ns());
    traj_pub_->write(current_);
  }
  void publish_planner_status() noexcept {
    stamp(pstatus_.header, msg::kFrameMapEnu, ++pstatus_seq_, loop_->now_ns());
    pstatus_pub_->write(pstatus_);
  }

  const ProcessConfig* cfg_ = nullptr;
  ClockedLoop* loop_ = nullptr;
  PlannerConfig planner_config_;
  std::optional<PlanningWorld> world_;
  std::unique_ptr<Planner> planner_;
  std::optional<Subscription<msg::Goal>> goal_;
  std::optional<Subscription<msg::Odometry>> odom_;
  std::optional<Subscription<msg::AutopilotStatus>> autopilot_;
  std::optional<Publication<msg::Trajectory>> traj_pub_;
  std::optional<Publication<msg::PlannerStatus>> pstatus_pub_;
  std::optional<Publication<msg::FlightState>> flight_pub_;
  guidance::FlightLimits limits_;
  std::optional<guidance::FlightStateMachine> fsm_;
  guidance::FlightInputs fin_;
  msg::Trajectory current_{};
  msg::PlannerStatus pstatus_{};
  msg::FlightState fstate_{};
  bool link_configured_ = false, have_current_ = false, last_plan_ok_ = false, at_goal_seen_ = false;
  bool hold_published_ = false, restart_logged_ = false;  // restart: "start from the odometry" logged for this stretch
  FlightState hold_for_ = FlightState::kIdle;  // the state the current hold trajectory was made for
  std::uint32_t goal_id_seen_ = 0, plan_id_ = 0, planned_goal_id_ = 0, fsm_goal_id_seen_ = 0;
  std::uint8_t command_seen_ = 255, fsm_command_seen_ = 255;
  std::uint64_t traj_seq_ = 0, pstatus_seq_ = 0, fstate_seq_ = 0, next_fstate_ns_ = 0, next_plan_ns_ = 0;
  std::uint64_t replan_ns_ = 0, latency_ns_ = 0, last_tracking_stamp_ns_ = 0;
  std::string last_logged_error_;
};
}  // namespace

std::unique_ptr<Node> make_planner_node() { return std::make_unique<PlannerNode>(); }

int run_planner(const CommonOptions& options) {
  return run_node(kName, options, [] { return make_planner_node(); });
}

}  // namespace apace::rt

// apace-planner: loads the scenario (map + feature cloud) once, keeps the latest odometry
// and goal, and replans every planner.replan_period_s and whenever the goal changes. A plan
// starts from the current trajectory's state at now + expected_latency_s (so consecutive
// trajectories join), shifted by the deviation when the odometry is too far from it
// (guidance/plan_start.hpp), or from the odometry when there is no current trajectory. Every plan runs under the planner's deadline (0.25 s); a
// failed plan keeps the last valid trajectory (re-sent with a fresh stamp).
// The flight state machine (guidance/flight_state.hpp; when to plan: plan_decision.hpp) runs here on the goal commands, the estimator
// state (odometry), the planner's own results and the autopilot inputs (flight.autopilot_link:
// none = connected); it gates planning: fly-to goals are planned in offboard / tracking (and
// in hold for a new goal with a tracking estimator), hold and land publish a hold trajectory.
// Every transition is logged and published on rt/apace/flight_state (also once a second).
#include <cmath>
#include <sstream>

#include "apace/guidance/flight_state.hpp"
#include "apace/guidance/plan_decision.hpp"
#include "apace/guidance/plan_start.hpp"
#include "apace/guidance/trajectory_sampler.hpp"
#include "apace/planner/planner_config.hpp"
#include "apace/rt/autopilot_inputs.hpp"
#include "apace/rt/guidance_messages.hpp"
#include "apace/rt/processes.hpp"
#include "apace/rt/tracing.hpp"
#include "apace/rt/trajectory_message.hpp"
#include "apace/scenario/scenario.hpp"

namespace apace::rt {

namespace {
using guidance::FlightState;
using guidance::GoalCommandInput;
using guidance::TransitionReason;
std::int64_t to_ns(double s) { return static_cast<std::int64_t>(s * 1e9); }
}  // namespace

int run_planner(const CommonOptions& options) {
  constexpr std::string_view kName = "apace-planner";
  const LogDrain log_drain;  // log lines leave from its thread (rt_log.hpp)
  // First: a SIGTERM during a long start-up (world build, renderer) ends the process cleanly.
  const auto& stop = install_stop_signals();
  auto cfg = load_with_overrides(options);
  if (log_failure(kName, cfg)) return 2;
  auto scenario = load_scenario(cfg->scenario);
  if (log_failure(kName, scenario)) return 2;
  PlannerConfig planner_config;
  if (!cfg->planner.planner_config.empty()) {
    auto pc = load_planner_config(cfg->planner.planner_config);
    if (log_failure(kName, pc)) return 2;
    planner_config = *pc;
  }
  // Lock-step replay is bit-identical only without wall-time limits: iterations bound the plan.
  if (cfg->clock.source == "lockstep") planner_config = iteration_budgets_only(planner_config);
  auto world = build_world(*scenario);
  if (log_failure(kName, world)) return 2;
  auto planner = make_planner(cfg->planner.method, *world, planner_config);
  if (log_failure(kName, planner)) return 2;
  install_lttng_tracing();  // plan and stage boundaries as LTTng events, when built in
  auto transport = open_transport(kName, *cfg);
  if (log_failure(kName, transport)) return 1;
  const Participant& pp = transport->participant;
  auto goal_topic = Topic<msg::Goal>::create(pp);
  auto odom_topic = Topic<msg::Odometry>::create(pp);
  auto traj_topic = Topic<msg::Trajectory>::create(pp);
  auto pstatus_topic = Topic<msg::PlannerStatus>::create(pp);
  auto lstatus_topic = Topic<msg::LoopStatus>::create(pp);
  auto flight_topic = Topic<msg::FlightState>::create(pp);
  auto autopilot_topic = Topic<msg::AutopilotStatus>::create(pp);
  if (log_failure(kName, first_error(goal_topic, odom_topic, traj_topic, pstatus_topic, lstatus_topic, flight_topic,
                                     autopilot_topic)))
    return 1;
  auto goal_reader = Reader<msg::Goal>::create(pp, *goal_topic);
  auto odom_reader = Reader<msg::Odometry>::create(pp, *odom_topic);
  auto traj_writer = Writer<msg::Trajectory>::create(pp, *traj_topic);
  auto pstatus_writer = Writer<msg::PlannerStatus>::create(pp, *pstatus_topic);
  auto lstatus_writer = Writer<msg::LoopStatus>::create(pp, *lstatus_topic);
  auto flight_writer = Writer<msg::FlightState>::create(pp, *flight_topic);
  auto autopilot_reader = Reader<msg::AutopilotStatus>::create(pp, *autopilot_topic);
  if (log_failure(kName, first_error(goal_reader, odom_reader, traj_writer, pstatus_writer, lstatus_writer,
                                     flight_writer, autopilot_reader)))
    return 1;
  // Polls inputs at 50 Hz; planning runs inside the iteration.
  auto loop_r = ClockedLoop::create(pp, kName, 20'000'000, cfg->clock, stop);
  if (log_failure(kName, loop_r)) return 1;
  ClockedLoop& loop = *loop_r;
  if (log_failure(kName, first_error(loop.gate_input(msg::ClockTopic::kGoal, *goal_reader),
                                     loop.gate_input(msg::ClockTopic::kOdometry, *odom_reader))))
    return 1;
  log_line(kName, "info", "planner=" + cfg->planner.method + " scenario=" + cfg->scenario + " deadline_s=" +
                              std::to_string(planner_config.deadline_s));

  msg::Goal goal{};
  msg::Odometry odom{};
  msg::Trajectory current{};
  msg::PlannerStatus pstatus{};
  msg::LoopStatus lstatus{};
  bool have_goal = false, have_odom = false, have_current = false;
  std::uint32_t goal_id_seen = 0, plan_id = 0;
  std::uint8_t command_seen = 255;
  std::uint64_t traj_seq = 0, pstatus_seq = 0, lstatus_seq = 0, dds_errors = 0;
  ReceiveCounters goal_rx, odom_rx;
  const auto replan_ns = static_cast<std::uint64_t>(cfg->planner.replan_period_s * 1e9);
  const auto latency_ns = static_cast<std::uint64_t>(cfg->planner.expected_latency_s * 1e9);
  const auto status_period_ns = static_cast<std::uint64_t>(cfg->status_period_s * 1e9);
  std::uint64_t next_plan_ns = 0, next_status_ns = loop.now_ns() + status_period_ns;
  const std::uint64_t end_ns = loop.stop_time_ns(options.duration_s);
  std::atomic<bool> done{false};
  std::string last_logged_error;
  bool restart_logged = false;  // "start from the odometry" logged for the current stretch

  guidance::FlightLimits limits;
  limits.link_timeout_ns = to_ns(cfg->flight.link_timeout_s);
  limits.estimator_timeout_ns = to_ns(cfg->flight.estimator_timeout_s);
  limits.planner_timeout_ns = to_ns(cfg->flight.planner_timeout_s);
  limits.estimator_land_timeout_ns = to_ns(cfg->flight.estimator_land_after_s);
  guidance::FlightStateMachine fsm(limits);
  guidance::FlightInputs fin;
  msg::FlightState fstate{};
  std::uint64_t fstate_seq = 0, next_fstate_ns = 0;
  std::uint32_t planned_goal_id = 0, fsm_goal_id_seen = 0;
  std::uint8_t fsm_command_seen = 255;
  bool last_plan_ok = false, at_goal_seen = false, hold_published = false;
  std::uint64_t last_tracking_stamp_ns = 0;
  FlightState hold_for = FlightState::kIdle;  // the state the current hold trajectory was made for
  // autopilot_status: the autopilot inputs come from rt/apace/autopilot/status (apace-setpoint's
  // link). Its last_heard_ns stops moving when the link or apace-setpoint goes away, so the
  // link timeout applies either way.
  const bool link_configured = cfg->flight.autopilot_link != "none";
  if (link_configured)
    if (auto g = loop.gate_input(msg::ClockTopic::kAutopilotStatus, *autopilot_reader); log_failure(kName, g)) return 1;
  msg::AutopilotStatus autopilot{};
  ReceiveCounters autopilot_rx;
  log_line(kName, "info", "flight state machine: autopilot_link=" + cfg->flight.autopilot_link +
                              (link_configured ? "" : " (no link input: the autopilot counts as connected, armed, offboard)"));
  auto publish_flight_state = [&](std::uint64_t now_ns) {
    stamp(fstate.header, msg::kFrameMapEnu, ++fstate_seq, now_ns);
    fstate.state = static_cast<std::uint8_t>(fsm.state());
    fstate.link_configured = link_configured;
    fstate.goal_id = have_goal ? goal.goal_id : 0;
    fstate.transitions = fsm.transitions();
    if (!flight_writer->write(fstate)) ++dds_errors;
    next_fstate_ns = now_ns + 1'000'000'000ull;
  };

  // Stamped when published (after planning), so its age at the setpoint is the transport's.
  auto publish_current = [&](std::uint64_t) {
    stamp(current.header, msg::kFrameMapEnu, ++traj_seq, loop.now_ns());
    if (!traj_writer->write(current)) ++dds_errors;
  };

  loop.report_output(msg::ClockTopic::kTrajectory, [&] { return traj_seq; });
  apply_schedule_entry(kName, "plan", *cfg);
  auto body = [&](std::uint64_t now_ns) {
    if (stop.load(std::memory_order_relaxed) || (end_ns != 0 && now_ns >= end_ns)) {
      done.store(true, std::memory_order_relaxed);
      return;
    }
    if (auto r = take_latest_valid(*goal_reader, goal, goal_rx); !r) ++dds_errors;
    else if (*r) have_goal = true;
    if (auto r = take_latest_valid(*odom_reader, odom, odom_rx); !r) ++dds_errors;
    else if (*r) have_odom = true;
    if (now_ns >= next_status_ns) {
      next_status_ns += status_period_ns;
      fill_loop_status(lstatus, kName, "plan", ++lstatus_seq, now_ns, loop, goal_rx.rejected() + odom_rx.rejected(),
                       traj_writer->counters());
      if (!lstatus_writer->write(lstatus)) ++dds_errors;
    }

    // Flight state machine: inputs of this iteration, at most one transition.
    if (!link_configured) {
      fin.autopilot_heartbeat_ns = now_ns;
      fin.armed = fin.offboard = true;
      fin.landed = false;
    } else if (auto r = take_latest_valid(*autopilot_reader, autopilot, autopilot_rx); !r) {
      ++dds_errors;
    } else if (*r) {
      apply_autopilot_status(autopilot, fin);
    }
    // The estimator counts as lost when no tracking odometry came for flight.estimator_timeout_s
    // (stale, or lost / initializing all that time): a single lost frame, after which the VO
    // re-initialises at once, does not stop a flight.
    if (have_odom && odom.estimator_state == static_cast<std::uint8_t>(msg::EstimatorState::kTracking))
      last_tracking_stamp_ns = std::max(last_tracking_stamp_ns, odom.header.stamp_ns);
    fin.odometry_stamp_ns = last_tracking_stamp_ns;
    fin.estimator_tracking = last_tracking_stamp_ns != 0;
    fin.trajectory_valid = have_goal && last_plan_ok && planned_goal_id == goal.goal_id &&
                           goal.command == static_cast<std::uint8_t>(msg::GoalCommand::kFlyTo);
    fin.at_goal = at_goal_seen;
    fin.command = GoalCommandInput::kNone;
    if (have_goal && (goal.goal_id != fsm_goal_id_seen || goal.command != fsm_command_seen)) {
      fsm_goal_id_seen = goal.goal_id;
      fsm_command_seen = goal.command;
      fin.command = command_input(goal.command);
    }
    if (const guidance::Transition t = fsm.update(fin, now_ns); t.changed()) {
      fstate.previous_state = static_cast<std::uint8_t>(t.from);
      fstate.reason = static_cast<std::uint8_t>(t.reason);
      fstate.last_transition_ns = now_ns;
      const bool failsafe = t.reason == TransitionReason::kEstimatorLost || t.reason == TransitionReason::kLinkLost ||
                            t.reason == TransitionReason::kPlannerFailure;
      LogLine(kName, failsafe ? LogLevel::kWarn : LogLevel::kInfo)
          << "flight state " << state_name(t.from) << " -> " << state_name(t.to) << " (reason " << reason_name(t.reason)
          << ")";
      publish_flight_state(now_ns);
      // A goal that came before offboard (the state machine ignores it there) is taken now.
      if (t.to == FlightState::kOffboard) fsm_goal_id_seen = 0, fsm_command_seen = 255;
    } else if (now_ns >= next_fstate_ns) {
      publish_flight_state(now_ns);
    }

    if (!have_goal || !have_odom) return;
    const FlightState fs = fsm.state();
    guidance::PlanInputs pin;
    pin.state = fs;
    pin.goal_pending = fsm.goal_pending();
    pin.estimator_ok = fin.estimator_tracking &&
                       now_ns <= last_tracking_stamp_ns + static_cast<std::uint64_t>(limits.estimator_timeout_ns);
    pin.command = command_input(goal.command);
    pin.goal_changed = goal.goal_id != goal_id_seen || goal.command != command_seen;
    pin.hold_published = hold_published;
    pin.hold_for = hold_for;
    pin.replan_due = now_ns >= next_plan_ns;
    const guidance::PlanTiming timing = guidance::plan_timing(pin);
    if (timing.acknowledge) {  // no trajectory in this state; the goal waits
      goal_id_seen = goal.goal_id;
      command_seen = goal.command;
      pstatus.goal_id = goal.goal_id;
      stamp(pstatus.header, msg::kFrameMapEnu, ++pstatus_seq, loop.now_ns());
      if (!pstatus_writer->write(pstatus)) ++dds_errors;
    }
    if (!timing.act) return;
    goal_id_seen = goal.goal_id;
    command_seen = goal.command;
    next_plan_ns = now_ns + replan_ns;

    // Start state (plan_start.hpp): the current trajectory at t0, or shifted by the measured
    // deviation beyond max_start_deviation_m (a restart, which apace-setpoint rejoins).
    const std::uint64_t t0 = now_ns + latency_ns;
    PlanRequest req;
    req.goal_m = Eigen::Vector3d(goal.position_m[0], goal.position_m[1], goal.position_m[2]);
    const guidance::TrajectoryView current_view = view_of(current);
    const guidance::PlanStart start = guidance::plan_start(have_current ? &current_view : nullptr, vehicle_state_of(odom),
                                                           t0, cfg->planner.max_start_deviation_m, req);
    if (start.restart && !restart_logged)  // once per stretch of restarts
      LogLine(kName, LogLevel::kWarn) << "start from the odometry: " << start.deviation_m
                                      << " m from the current trajectory (planner.max_start_deviation_m)";
    restart_logged = start.restart;

    ++pstatus.plans;
    pstatus.goal_id = goal.goal_id;
    const auto command = static_cast<msg::GoalCommand>(goal.command);
    const bool at_goal = guidance::at_goal(req, cfg->planner.goal_tolerance_m);
    at_goal_seen = at_goal && command == msg::GoalCommand::kFlyTo;
    const guidance::PlanAction action = guidance::plan_action(pin, timing, at_goal, have_current);
    if (action != guidance::PlanAction::kPlan) {
      // Hold / land states, hold / land commands and an arrived goal: stay where the start
      // state is, re-sent as a heartbeat (landing itself is the autopilot's, through the link).
      if (action == guidance::PlanAction::kNewHold) {
        // Hold where the setpoints are now (the current trajectory at now), so the setpoint
        // stream does not jump; without a trajectory, at the start state (the odometry).
        double p[3] = {req.start.position_m.x(), req.start.position_m.y(), req.start.position_m.z()};
        double yaw = req.start_yaw_rad;
        std::uint64_t hold_start_ns = t0;
        if (have_current) {
          const guidance::TrajectorySample now_s = guidance::sample_trajectory(current_view, now_ns);
          for (int d = 0; d < 3; ++d) p[d] = now_s.position_m[d];
          if (now_s.has_yaw) yaw = now_s.yaw_rad;
          hold_start_ns = now_ns;
        }
        hold_trajectory(p, yaw, hold_start_ns, ++plan_id, goal.goal_id, current);
        have_current = true;
        hold_published = true;
        hold_for = fs;
        last_plan_ok = false;
        fin.last_valid_trajectory_ns = now_ns;
        LogLine(kName, LogLevel::kInfo)
            << "holding (flight state " << state_name(fs) << ", command "
            << (command == msg::GoalCommand::kFlyTo ? "fly_to" : command == msg::GoalCommand::kHold ? "hold" : "land")
            << (at_goal ? ", at goal" : "") << ")";
      }
      pstatus.last_status = 0;
      pstatus.planning_time_s = 0.0;
      publish_current(now_ns);
    } else {
      PlanResult result = (*planner)->plan(req);
      pstatus.planning_time_s = result.summary.planning_time_s;
      if (result.summary.planning_time_s > planner_config.deadline_s) ++pstatus.deadline_misses;
      Status converted = result.ok() ? to_message(result.trajectory, t0, plan_id + 1, goal.goal_id, current)
                                     : Status(make_error(result.summary.status, result.summary.message));
      if (result.ok() && converted) {
        ++plan_id;
        have_current = true;
        hold_published = false;
        last_plan_ok = true;
        planned_goal_id = goal.goal_id;
        fin.last_valid_trajectory_ns = now_ns;
        pstatus.last_status = 0;
        pstatus.length_m = result.summary.metrics.length_m;
        pstatus.duration_s = result.summary.metrics.duration_s;
        pstatus.min_clearance_m = result.summary.metrics.min_clearance_m;
        pstatus.max_speed_mps = result.summary.metrics.max_speed_mps;
        publish_current(now_ns);
        last_logged_error.clear();
      } else {
        ++pstatus.failures;
        last_plan_ok = false;
        pstatus.last_status = static_cast<std::uint8_t>(converted ? result.summary.status : converted.error().code);
        const std::string why = converted ? result.summary.message : converted.error().message;
        if (why != last_logged_error) {  // log a failure once until something else happens
          LogLine(kName, LogLevel::kWarn) << "plan failed (" << error_name(static_cast<ErrorCode>(pstatus.last_status))
                                          << "): " << why << (have_current ? "; keeping the last trajectory" : "");
          last_logged_error = why;
        }
        if (have_current) publish_current(now_ns);  // the last valid one, fresh stamp
      }
    }
    pstatus.plan_id = plan_id;
    stamp(pstatus.header, msg::kFrameMapEnu, ++pstatus_seq, loop.now_ns());
    if (!pstatus_writer->write(pstatus)) ++dds_errors;
  };
  auto r = loop.run(body, done);
  if (!r) log_line(kName, "error", r.error().text());
  if (!loop.failure().empty()) log_line(kName, "error", loop.failure());
  std::ostringstream extra;
  extra << "\"plans\":" << pstatus.plans << ",\"failures\":" << pstatus.failures
        << ",\"deadline_misses\":" << pstatus.deadline_misses << ",\"dropped\":{\"goal\":" << goal_rx.rejected()
        << ",\"odometry\":" << odom_rx.rejected() << "},\"dds_errors\":" << dds_errors;
  auto path = write_histograms(cfg->log_dir, kName, "plan", loop.stats(), extra.str());
  if (path) log_line(kName, "info", "histograms: " + *path);
  else log_line(kName, "warn", path.error().message);
  log_line(kName, "info", "stopped: " + extra.str());
  return r && loop.failure().empty() ? 0 : 1;
}

}  // namespace apace::rt

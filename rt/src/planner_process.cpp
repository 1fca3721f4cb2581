// apace-planner: loads the scenario (map + feature cloud) once, keeps the latest odometry
// and goal, and replans every planner.replan_period_s and whenever the goal changes. A plan
// starts from the current trajectory's state at now + expected_latency_s (so consecutive
// trajectories join), or from the odometry when there is no current trajectory or it has
// drifted from the odometry. Every plan runs under the planner's deadline (0.25 s); a
// failed plan keeps the last valid trajectory (re-sent with a fresh stamp).
#include <cmath>
#include <sstream>

#include "apace/planner/planner_config.hpp"
#include "apace/rt/processes.hpp"
#include "apace/rt/tracing.hpp"
#include "apace/rt/trajectory_message.hpp"
#include "apace/rt/trajectory_sampler.hpp"
#include "apace/scenario/scenario.hpp"

namespace apace::rt {

namespace {
double yaw_of(const msg::Odometry& o) {
  const double x = o.orientation_xyzw[0], y = o.orientation_xyzw[1], z = o.orientation_xyzw[2],
               w = o.orientation_xyzw[3];
  return std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
}
}  // namespace

int run_planner(const CommonOptions& options) {
  constexpr std::string_view kName = "apace-planner";
  auto cfg = load_with_overrides(options);
  if (!cfg) {
    log_line(kName, "error", cfg.error().message);
    return 2;
  }
  auto scenario = load_scenario(cfg->scenario);
  if (!scenario) {
    log_line(kName, "error", scenario.error().message);
    return 2;
  }
  PlannerConfig planner_config;
  if (!cfg->planner.planner_config.empty()) {
    auto pc = load_planner_config(cfg->planner.planner_config);
    if (!pc) {
      log_line(kName, "error", pc.error().message);
      return 2;
    }
    planner_config = *pc;
  }
  auto world = build_world(*scenario);
  if (!world) {
    log_line(kName, "error", world.error().message);
    return 2;
  }
  auto planner = make_planner(cfg->planner.method, *world, planner_config);
  if (!planner) {
    log_line(kName, "error", planner.error().message);
    return 2;
  }
  install_lttng_tracing();  // plan and stage boundaries as LTTng events, when built in
  const auto& stop = install_stop_signals();
  auto transport = open_transport(kName, *cfg);
  if (!transport) {
    log_line(kName, "error", transport.error().message);
    return 1;
  }
  const Participant& pp = transport->participant;
  auto goal_topic = Topic<msg::Goal>::create(pp);
  auto odom_topic = Topic<msg::Odometry>::create(pp);
  auto traj_topic = Topic<msg::Trajectory>::create(pp);
  auto pstatus_topic = Topic<msg::PlannerStatus>::create(pp);
  auto lstatus_topic = Topic<msg::LoopStatus>::create(pp);
  if (const Status s = first_error(goal_topic, odom_topic, traj_topic, pstatus_topic, lstatus_topic); !s) {
    log_line(kName, "error", s.error().message);
    return 1;
  }
  auto goal_reader = Reader<msg::Goal>::create(pp, *goal_topic);
  auto odom_reader = Reader<msg::Odometry>::create(pp, *odom_topic);
  auto traj_writer = Writer<msg::Trajectory>::create(pp, *traj_topic);
  auto pstatus_writer = Writer<msg::PlannerStatus>::create(pp, *pstatus_topic);
  auto lstatus_writer = Writer<msg::LoopStatus>::create(pp, *lstatus_topic);
  if (const Status s = first_error(goal_reader, odom_reader, traj_writer, pstatus_writer, lstatus_writer); !s) {
    log_line(kName, "error", s.error().message);
    return 1;
  }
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
  std::uint64_t next_plan_ns = 0, next_status_ns = monotonic_ns() + status_period_ns;
  const std::uint64_t end_ns = stop_time_ns(options.duration_s);
  std::atomic<bool> done{false};
  std::string last_logged_error;

  // Stamped when published (after planning), so its age at the setpoint is the transport's.
  auto publish_current = [&](std::uint64_t) {
    stamp(current.header, msg::kFrameMapEnu, ++traj_seq, monotonic_ns());
    if (!traj_writer->write(current)) ++dds_errors;
  };

  apply_schedule_entry(kName, "plan", *cfg);
  PeriodicLoop loop(20'000'000);  // polls inputs at 50 Hz; planning runs inside the iteration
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
    if (!have_goal || !have_odom) return;
    const bool goal_changed = goal.goal_id != goal_id_seen || goal.command != command_seen;
    if (!goal_changed && now_ns < next_plan_ns) return;
    goal_id_seen = goal.goal_id;
    command_seen = goal.command;
    next_plan_ns = now_ns + replan_ns;

    // Start state: the current trajectory at t0 (consecutive plans join), else the odometry.
    const std::uint64_t t0 = now_ns + latency_ns;
    PlanRequest req;
    req.goal_m = Eigen::Vector3d(goal.position_m[0], goal.position_m[1], goal.position_m[2]);
    const Eigen::Vector3d odom_p(odom.position_m[0], odom.position_m[1], odom.position_m[2]);
    bool from_trajectory = false;
    if (have_current) {
      const TrajectorySample s = sample_trajectory(current, t0);
      const Eigen::Vector3d p(s.position_m[0], s.position_m[1], s.position_m[2]);
      if ((p - odom_p).norm() <= cfg->planner.max_start_deviation_m) {
        req.start.position_m = p;
        req.start.velocity_mps = Eigen::Vector3d(s.velocity_mps[0], s.velocity_mps[1], s.velocity_mps[2]);
        req.start.acceleration_mps2 =
            Eigen::Vector3d(s.acceleration_mps2[0], s.acceleration_mps2[1], s.acceleration_mps2[2]);
        req.start_yaw_rad = s.has_yaw ? s.yaw_rad : yaw_of(odom);
        req.start_yaw_rate_radps = s.has_yaw ? s.yaw_rate_radps : 0.0;
        from_trajectory = true;
      }
    }
    if (!from_trajectory) {
      req.start.position_m = odom_p;
      req.start.velocity_mps = Eigen::Vector3d(odom.velocity_mps[0], odom.velocity_mps[1], odom.velocity_mps[2]);
      req.start.acceleration_mps2.setZero();
      req.start_yaw_rad = yaw_of(odom);
      req.start_yaw_rate_radps = 0.0;
    }

    ++pstatus.plans;
    pstatus.goal_id = goal.goal_id;
    const auto command = static_cast<msg::GoalCommand>(goal.command);
    const bool at_goal = (req.start.position_m - req.goal_m).norm() < cfg->planner.goal_tolerance_m &&
                         req.start.velocity_mps.norm() < 0.1;
    if (command != msg::GoalCommand::kFlyTo || at_goal) {
      // Hold / land (landing itself belongs to the flight state machine, not done yet) and an
      // arrived goal: stay where the start state is, re-sent as a heartbeat.
      if (goal_changed || !have_current) {
        const double p[3] = {req.start.position_m.x(), req.start.position_m.y(), req.start.position_m.z()};
        hold_trajectory(p, req.start_yaw_rad, t0, ++plan_id, goal.goal_id, current);
        have_current = true;
        log_line(kName, "info", command == msg::GoalCommand::kFlyTo ? "at goal: holding" : "hold command: holding");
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
        pstatus.last_status = 0;
        pstatus.length_m = result.summary.metrics.length_m;
        pstatus.duration_s = result.summary.metrics.duration_s;
        pstatus.min_clearance_m = result.summary.metrics.min_clearance_m;
        pstatus.max_speed_mps = result.summary.metrics.max_speed_mps;
        publish_current(now_ns);
        last_logged_error.clear();
      } else {
        ++pstatus.failures;
        pstatus.last_status = static_cast<std::uint8_t>(converted ? result.summary.status : converted.error().code);
        const std::string why = converted ? result.summary.message : converted.error().message;
        if (why != last_logged_error) {  // log a failure once until something else happens
          log_line(kName, "warn", "plan failed (" + std::string(error_name(static_cast<ErrorCode>(pstatus.last_status))) +
                                      "): " + why + (have_current ? "; keeping the last trajectory" : ""));
          last_logged_error = why;
        }
        if (have_current) publish_current(now_ns);  // the last valid one, fresh stamp
      }
    }
    pstatus.plan_id = plan_id;
    stamp(pstatus.header, msg::kFrameMapEnu, ++pstatus_seq, monotonic_ns());
    if (!pstatus_writer->write(pstatus)) ++dds_errors;
  };
  auto r = loop.run(body, done);
  if (!r) log_line(kName, "error", r.error().text());
  std::ostringstream extra;
  extra << "\"plans\":" << pstatus.plans << ",\"failures\":" << pstatus.failures
        << ",\"deadline_misses\":" << pstatus.deadline_misses << ",\"dropped\":{\"goal\":" << goal_rx.rejected()
        << ",\"odometry\":" << odom_rx.rejected() << "},\"dds_errors\":" << dds_errors;
  auto path = write_histograms(cfg->log_dir, kName, "plan", loop.stats(), extra.str());
  if (path) log_line(kName, "info", "histograms: " + *path);
  else log_line(kName, "warn", path.error().message);
  log_line(kName, "info", "stopped: " + extra.str());
  return r ? 0 : 1;
}

}  // namespace apace::rt

#include "apace/app/log_requests.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>

#include "apace/guidance/plan_start.hpp"
#include "apace/hil/log_topics.hpp"
#include "apace/hil/mcap_reader.hpp"
#include "apace/rt/messages.hpp"
#include "apace/rt/guidance_messages.hpp"
#include "apace/rt/process_config.hpp"

namespace apace {

namespace {

constexpr const char* kOdometryTopic = "rt/apace/vio/odometry";
constexpr const char* kGoalTopic = "rt/apace/goal";
constexpr const char* kStatusTopic = "rt/apace/planner/status";
constexpr const char* kTrajectoryTopic = "rt/apace/planner/trajectory";

struct OdometryAt {
  std::uint64_t t = 0;      // log (receive) time
  std::uint64_t stamp = 0;  // header stamp: the flight's clock
  rt::msg::Odometry odom;
};
struct StampedOdometry {  // the same, ordered by header stamp (.t = stamp)
  std::uint64_t t = 0, log_t = 0;
  const rt::msg::Odometry* odom = nullptr;
};
struct TrajectoryAt {
  std::uint64_t t = 0;  // header stamp (published after planning)
  std::shared_ptr<const rt::msg::Trajectory> trajectory;
};
struct StatusAt {
  std::uint64_t log_t = 0, stamp = 0;
  std::uint32_t plan_id = 0;
  int last_status = 0;
  double planning_time_s = 0.0;
};
// One planning time: its log time (for the goal), the planner's "now" on the flight's clock
// and, when known, the t0 the planner used.
struct Attempt {
  std::uint64_t log_t = 0, now = 0, t0 = 0;
  bool t0_known = false, now_known = false;
  int logged_status = -1;
};
struct GoalAt {
  std::uint64_t t = 0;
  std::uint32_t id = 0;
  bool fly_to = false;
  Eigen::Vector3d position_m;
};

Error in_file(const std::string& path, const Error& e) { return Error{e.code, path + ": " + e.message}; }

// The latest entry at or before t (by .t), or nullptr.
template <class T>
const T* latest_at(const std::vector<T>& v, std::uint64_t t) {
  auto it = std::upper_bound(v.begin(), v.end(), t, [](std::uint64_t x, const T& e) { return x < e.t; });
  return it == v.begin() ? nullptr : &*(it - 1);
}

template <class T>
void sort_by_time(std::vector<T>& v) {
  std::stable_sort(v.begin(), v.end(), [](const T& a, const T& b) { return a.t < b.t; });
}

}  // namespace

const char* start_source_name(StartSource s) noexcept {
  switch (s) {
    case StartSource::kTrajectory: return "trajectory";
    case StartSource::kRestart: return "restart";
    case StartSource::kOdometry: return "odometry";
  }
  return "odometry";
}

Status apply_process_config(const std::string& path, LogRequestOptions* options) {
  auto cfg = rt::load_process_config(path);
  if (!cfg) return Unexpected<Error>{cfg.error()};
  options->expected_latency_s = cfg->planner.expected_latency_s;
  options->max_start_deviation_m = cfg->planner.max_start_deviation_m;
  options->goal_tolerance_m = cfg->planner.goal_tolerance_m;
  return {};
}

std::vector<PlanRequest> LogRequests::plan_requests() const {
  std::vector<PlanRequest> out;
  out.reserve(requests.size());
  for (const LogRequest& r : requests) out.push_back(r.request);
  return out;
}

Result<LogRequests> log_plan_requests(const std::string& path, const Eigen::Vector3d& scenario_goal_m,
                                      const LogRequestOptions& options) {
  if (options.times == LogRequestTimes::kEven && options.even_count < 1) {
    return make_error(ErrorCode::kInvalidArgument, "log requests: the even count must be >= 1");
  }
  auto reader = hil::mcap::McapReader::open_file(path);
  if (!reader) return Unexpected<Error>{in_file(path, reader.error())};

  LogRequests out;
  out.path = path;
  out.odometry_topic = options.ground_truth ? rt::kGroundTruthTopic : kOdometryTopic;
  // Odometry_ on either topic (the ground truth is the same type on its own topic).
  const hil::LogTopic* odom_t = hil::find_log_type("apace_msgs/msg/Odometry");
  const hil::LogTopic* goal_t = hil::find_log_topic(kGoalTopic);
  const hil::LogTopic* status_t = hil::find_log_topic(kStatusTopic);
  const hil::LogTopic* traj_t = hil::find_log_topic(kTrajectoryTopic);
  if (!odom_t || !goal_t || !status_t || !traj_t) {
    return make_error(ErrorCode::kNotConfigured, "log requests: topic table incomplete");
  }

  std::map<std::uint16_t, std::string> topic_of;
  std::vector<OdometryAt> odometry;
  std::vector<GoalAt> goals;
  std::vector<StatusAt> statuses;
  std::vector<TrajectoryAt> trajectories;
  std::uint64_t last_plans = 0;
  bool any_status = false;
  std::vector<std::uint8_t> scratch;
  // Aligned storage for one decoded sample of the largest type read here.
  const std::size_t sample_bytes =
      std::max({odom_t->sample_size(), goal_t->sample_size(), status_t->sample_size(), traj_t->sample_size()});
  std::vector<std::max_align_t> sample((sample_bytes + sizeof(std::max_align_t) - 1) / sizeof(std::max_align_t));
  Status decode_error;

  hil::mcap::ScanCallbacks cb;
  cb.channel = [&](const hil::mcap::Channel& c) { topic_of[c.id] = c.topic; };
  cb.message = [&](const hil::mcap::MessageView& m) {
    const auto it = topic_of.find(m.channel_id);
    if (it == topic_of.end()) return true;
    const std::string& topic = it->second;
    const hil::LogTopic* t = nullptr;
    if (topic == out.odometry_topic) {
      t = odom_t;
    } else if (topic == kGoalTopic) {
      t = goal_t;
    } else if (topic == kStatusTopic) {
      t = status_t;
    } else if (topic == kTrajectoryTopic) {
      t = traj_t;
    } else {
      return true;
    }
    if (auto st = hil::deserialize_cdr(*t, m.data, m.size, sample.data(), scratch); !st) {
      decode_error = make_error(ErrorCode::kParseError, topic + " message #" + std::to_string(m.sequence) +
                                                            " (log time " + std::to_string(m.log_time_ns) +
                                                            " ns): " + st.error().message);
      return false;
    }
    if (t == odom_t) {
      ++out.odometry_messages;
      const auto& o = *reinterpret_cast<const rt::msg::Odometry*>(sample.data());
      const auto state = static_cast<rt::msg::EstimatorState>(o.estimator_state);
      if (rt::check(o) != rt::Rejection::kNone || state == rt::msg::EstimatorState::kInitializing ||
          state == rt::msg::EstimatorState::kLost) {
        ++out.rejected_odometry;
        return true;
      }
      odometry.push_back({m.log_time_ns, o.header.stamp_ns, o});
    } else if (t == goal_t) {
      const auto& g = *reinterpret_cast<const rt::msg::Goal*>(sample.data());
      if (rt::check(g) != rt::Rejection::kNone) return true;
      goals.push_back({m.log_time_ns, g.goal_id, g.command == static_cast<std::uint8_t>(rt::msg::GoalCommand::kFlyTo),
                       Eigen::Vector3d(g.position_m[0], g.position_m[1], g.position_m[2])});
    } else if (t == traj_t) {
      ++out.trajectory_messages;
      const auto& tr = *reinterpret_cast<const rt::msg::Trajectory*>(sample.data());
      if (rt::check(tr) == rt::Rejection::kNone) {
        trajectories.push_back({tr.header.stamp_ns, std::make_shared<const rt::msg::Trajectory>(tr)});
      }
    } else {
      // A status goes out after every attempt and also while there is nothing to plan; a new
      // attempt is one whose counter moved.
      const auto& s = *reinterpret_cast<const rt::msg::PlannerStatus*>(sample.data());
      // (A restarted planner counts from 1 again.)
      if (s.plans > 0 && (!any_status || s.plans != last_plans)) {
        statuses.push_back({m.log_time_ns, s.header.stamp_ns, s.plan_id, s.last_status, s.planning_time_s});
      }
      any_status = true;
      last_plans = s.plans;
    }
    return true;
  };
  hil::mcap::ScanProgress progress;
  const Status scanned = reader->scan(cb, &progress);
  if (!decode_error) return Unexpected<Error>{in_file(path, decode_error.error())};
  if (!scanned) {
    return make_error(scanned.error().code,
                      path + ": " + scanned.error().message + " (the log is readable up to byte " +
                          std::to_string(progress.valid_end) +
                          "; `apace-log recover` writes a complete copy of what is there)");
  }
  if (odometry.empty()) {
    return make_error(ErrorCode::kInvalidArgument,
                      path + ": no usable odometry on " + out.odometry_topic + " (" +
                          std::to_string(out.odometry_messages) + " messages, " +
                          std::to_string(out.rejected_odometry) + " rejected or not tracking)" +
                          (options.ground_truth ? "" : "; a HIL log has the true state: --ground-truth"));
  }
  sort_by_time(odometry);
  sort_by_time(goals);
  sort_by_time(trajectories);
  std::stable_sort(statuses.begin(), statuses.end(), [](const StatusAt& a, const StatusAt& b) { return a.log_t < b.log_t; });
  out.flight_s = static_cast<double>(odometry.back().t - odometry.front().t) * 1e-9;
  out.first_odometry_log_ns = odometry.front().t;
  std::vector<StampedOdometry> by_stamp;
  by_stamp.reserve(odometry.size());
  for (const OdometryAt& o : odometry) by_stamp.push_back({o.stamp, o.t, &o.odom});
  sort_by_time(by_stamp);
  const auto latency_ns = static_cast<std::uint64_t>(std::max(0.0, options.expected_latency_s) * 1e9);

  std::vector<Attempt> times;
  if (options.times == LogRequestTimes::kEven) {
    out.times = "even";
    const std::uint64_t t0 = odometry.front().t, span = odometry.back().t - t0;
    const int n = options.even_count;
    for (int i = 0; i < n; ++i) {
      Attempt a;
      a.log_t = n == 1 ? t0 : t0 + static_cast<std::uint64_t>(static_cast<double>(span) * i / (n - 1));
      if (const OdometryAt* o = latest_at(odometry, a.log_t)) a.now = o->stamp, a.now_known = true;
      times.push_back(a);
    }
  } else if (!statuses.empty()) {
    out.times = "planner_status";
    for (const StatusAt& s : statuses) {
      // The status is stamped after the attempt; the attempt began planning_time_s earlier.
      Attempt a;
      a.log_t = s.log_t;
      a.now = s.stamp - std::min(s.stamp, static_cast<std::uint64_t>(std::max(0.0, s.planning_time_s) * 1e9));
      a.now_known = true;
      a.logged_status = s.last_status;
      // A successful attempt published its trajectory (plan_id) before the status: its start is t0.
      const TrajectoryAt* produced = latest_at(trajectories, s.stamp);
      if (s.last_status == 0 && produced && produced->t >= a.now && produced->trajectory->plan_id == s.plan_id) {
        a.t0 = produced->trajectory->start_time_ns;
        a.t0_known = true;
      }
      times.push_back(a);
    }
  } else if (!trajectories.empty()) {
    out.times = "trajectory";
    for (std::size_t i = 0; i < trajectories.size(); ++i) {
      const rt::msg::Trajectory& tr = *trajectories[i].trajectory;
      Attempt a;
      // Its header stamp on the flight's clock; no log time was kept for it, so the goal is
      // looked up at the latest odometry received by then.
      const StampedOdometry* o = latest_at(by_stamp, trajectories[i].t);
      a.log_t = o ? o->log_t : 0;
      const bool new_plan = i == 0 || trajectories[i - 1].trajectory->plan_id != tr.plan_id;
      a.t0 = new_plan ? tr.start_time_ns : trajectories[i].t + latency_ns;
      a.t0_known = true;
      a.now = a.t0 - std::min(a.t0, latency_ns);
      a.now_known = true;
      times.push_back(a);
    }
  } else {
    return make_error(ErrorCode::kInvalidArgument,
                      path + ": no planner status or trajectory messages (the planner was not recorded); "
                             "--log-even N replans at N times evenly over the flight");
  }
  out.planning_times = times.size();
  out.goal = goals.empty() ? "scenario" : "log";
  for (const Attempt& a : times) {
    // The planner's odometry: the latest stamped by its "now" (else received by the log time).
    const rt::msg::Odometry* odom = nullptr;
    if (a.now_known) {
      if (const StampedOdometry* o = latest_at(by_stamp, a.now)) odom = o->odom;
    } else if (const OdometryAt* o = latest_at(odometry, a.log_t)) {
      odom = &o->odom;
    }
    if (!odom) {
      ++out.skipped_no_odometry;
      continue;
    }
    const std::uint64_t t = a.log_t;
    LogRequest r;
    r.log_time_ns = t;
    r.logged_status = a.logged_status;
    if (goals.empty()) {
      r.request.goal_m = scenario_goal_m;
    } else {
      const GoalAt* g = latest_at(goals, t);
      if (!g || !g->fly_to) {
        ++out.skipped_no_goal;
        continue;
      }
      r.request.goal_m = g->position_m;
      r.goal_id = g->id;
    }
    // The planner's current trajectory: the latest published before the attempt began.
    const rt::msg::Trajectory* current = nullptr;
    if (!options.odometry_start && a.now_known && a.now > 0) {
      if (const TrajectoryAt* c = latest_at(trajectories, a.now - 1)) current = c->trajectory.get();
    }
    const std::uint64_t t0 = a.t0_known ? a.t0 : a.now + latency_ns;
    const guidance::TrajectoryView current_view = current ? rt::view_of(*current) : guidance::TrajectoryView{};
    const guidance::PlanStart start = guidance::plan_start(current ? &current_view : nullptr, rt::vehicle_state_of(*odom),
                                                           t0, options.max_start_deviation_m, r.request);
    r.start_source = current == nullptr ? StartSource::kOdometry
                                        : (start.restart ? StartSource::kRestart : StartSource::kTrajectory);
    r.start_deviation_m = start.deviation_m;
    if ((r.request.start.position_m - r.request.goal_m).norm() < options.goal_tolerance_m) {
      ++out.skipped_at_goal;
      continue;
    }
    ++(r.start_source == StartSource::kTrajectory ? out.from_trajectory
       : r.start_source == StartSource::kRestart  ? out.restarts
                                                  : out.from_odometry);
    out.requests.push_back(r);
  }
  if (out.requests.empty()) {
    return make_error(ErrorCode::kInvalidArgument,
                      path + ": no planning request left of " + std::to_string(out.planning_times) + " " + out.times +
                          " times (" + std::to_string(out.skipped_no_odometry) + " before any odometry, " +
                          std::to_string(out.skipped_no_goal) + " without a fly-to goal, " +
                          std::to_string(out.skipped_at_goal) + " at the goal)");
  }
  return out;
}

}  // namespace apace

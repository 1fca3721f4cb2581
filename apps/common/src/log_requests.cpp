#include "apace/app/log_requests.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>

#include "apace/hil/log_topics.hpp"
#include "apace/hil/mcap_reader.hpp"
#include "apace/rt/messages.hpp"

namespace apace {

namespace {

constexpr const char* kOdometryTopic = "rt/apace/vio/odometry";
constexpr const char* kGoalTopic = "rt/apace/goal";
constexpr const char* kStatusTopic = "rt/apace/planner/status";
constexpr const char* kTrajectoryTopic = "rt/apace/planner/trajectory";

struct OdometryAt {
  std::uint64_t t = 0;
  Eigen::Vector3d position_m, velocity_mps;
  double yaw_rad = 0.0;
};
struct GoalAt {
  std::uint64_t t = 0;
  std::uint32_t id = 0;
  bool fly_to = false;
  Eigen::Vector3d position_m;
};

// Body yaw of the odometry's quaternion (the planner's own start yaw).
double yaw_of(const rt::msg::Odometry& o) {
  const double x = o.orientation_xyzw[0], y = o.orientation_xyzw[1], z = o.orientation_xyzw[2],
               w = o.orientation_xyzw[3];
  return std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
}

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
  if (!odom_t || !goal_t || !status_t) {
    return make_error(ErrorCode::kNotConfigured, "log requests: topic table incomplete");
  }

  std::map<std::uint16_t, std::string> topic_of;
  std::vector<OdometryAt> odometry;
  std::vector<GoalAt> goals;
  std::vector<std::uint64_t> status_times, trajectory_times;
  std::uint64_t last_plans = 0;
  bool any_status = false;
  std::vector<std::uint8_t> scratch;
  // Aligned storage for one decoded sample of the largest type read here.
  const std::size_t sample_bytes = std::max({odom_t->sample_size(), goal_t->sample_size(), status_t->sample_size()});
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
      trajectory_times.push_back(m.log_time_ns);  // only its time is used
      return true;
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
      odometry.push_back({m.log_time_ns, Eigen::Vector3d(o.position_m[0], o.position_m[1], o.position_m[2]),
                          Eigen::Vector3d(o.velocity_mps[0], o.velocity_mps[1], o.velocity_mps[2]), yaw_of(o)});
    } else if (t == goal_t) {
      const auto& g = *reinterpret_cast<const rt::msg::Goal*>(sample.data());
      if (rt::check(g) != rt::Rejection::kNone) return true;
      goals.push_back({m.log_time_ns, g.goal_id, g.command == static_cast<std::uint8_t>(rt::msg::GoalCommand::kFlyTo),
                       Eigen::Vector3d(g.position_m[0], g.position_m[1], g.position_m[2])});
    } else {
      // A status goes out after every attempt and also while there is nothing to plan; a new
      // attempt is one whose counter moved.
      const auto& s = *reinterpret_cast<const rt::msg::PlannerStatus*>(sample.data());
      // (A restarted planner counts from 1 again.)
      if (s.plans > 0 && (!any_status || s.plans != last_plans)) status_times.push_back(m.log_time_ns);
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
  std::sort(status_times.begin(), status_times.end());
  std::sort(trajectory_times.begin(), trajectory_times.end());
  out.flight_s = static_cast<double>(odometry.back().t - odometry.front().t) * 1e-9;

  std::vector<std::uint64_t> times;
  if (options.times == LogRequestTimes::kEven) {
    out.times = "even";
    const std::uint64_t t0 = odometry.front().t, span = odometry.back().t - t0;
    const int n = options.even_count;
    for (int i = 0; i < n; ++i) {
      times.push_back(n == 1 ? t0
                             : t0 + static_cast<std::uint64_t>(static_cast<double>(span) * i / (n - 1)));
    }
  } else if (!status_times.empty()) {
    out.times = "planner_status";
    times = status_times;
  } else if (!trajectory_times.empty()) {
    out.times = "trajectory";
    times = trajectory_times;
  } else {
    return make_error(ErrorCode::kInvalidArgument,
                      path + ": no planner status or trajectory messages (the planner was not recorded); "
                             "--log-even N replans at N times evenly over the flight");
  }
  out.planning_times = times.size();
  out.goal = goals.empty() ? "scenario" : "log";
  for (const std::uint64_t t : times) {
    const OdometryAt* o = latest_at(odometry, t);
    if (!o) {
      ++out.skipped_no_odometry;
      continue;
    }
    LogRequest r;
    r.log_time_ns = t;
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
    if ((o->position_m - r.request.goal_m).norm() < options.goal_tolerance_m) {
      ++out.skipped_at_goal;
      continue;
    }
    r.request.start.position_m = o->position_m;
    r.request.start.velocity_mps = o->velocity_mps;
    r.request.start_yaw_rad = o->yaw_rad;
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

// The HIL run report: log reading and the metrics (see hil_report.hpp).
#include "apace/hil/hil_report.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <unordered_map>

#include "apace/hil/log_topics.hpp"
#include "apace/hil/mcap_reader.hpp"
#include "apace/rt/messages.hpp"

namespace apace::hil {
namespace {

Eigen::Vector3d vec(const double* a) { return Eigen::Vector3d(a[0], a[1], a[2]); }

LogOdometry odometry_of(const rt::msg::Odometry& o, std::uint64_t log_ns) {
  LogOdometry x;
  x.stamp_ns = o.header.stamp_ns, x.seq = o.header.seq, x.receive_ns = log_ns;
  x.p = vec(o.position_m), x.v = vec(o.velocity_mps);
  x.estimator_state = o.estimator_state;
  return x;
}

}  // namespace

Result<HilLog> read_hil_log(const std::string& mcap_path) {
  auto reader = mcap::McapReader::open_file(mcap_path);
  if (!reader) return make_error(reader.error().code, mcap_path + ": " + reader.error().message);
  HilLog log;
  std::unordered_map<std::uint16_t, const LogTopic*> channels;
  std::vector<std::uint8_t> scratch;
  std::unique_ptr<std::max_align_t[]> storage;
  std::size_t storage_size = 0;
  std::int64_t offset_sp = std::numeric_limits<std::int64_t>::max(), offset_any = offset_sp;
  Status failure;
  mcap::ScanCallbacks cb;
  cb.channel = [&](const mcap::Channel& c) { channels[c.id] = find_log_topic(c.topic); };
  cb.message = [&](const mcap::MessageView& m) {
    const auto it = channels.find(m.channel_id);
    if (it == channels.end() || it->second == nullptr) return true;
    const LogTopic& t = *it->second;
    const std::string_view topic = t.topic;
    const bool wanted = topic == "rt/apace/vio/odometry" || topic == rt::kGroundTruthTopic ||
                        topic == "rt/apace/planner/status" || topic == "rt/apace/setpoint" ||
                        topic == "rt/apace/camera/frames" || topic == "rt/apace/goal";
    if (!wanted) return true;
    if (t.sample_size() > storage_size) {
      storage_size = t.sample_size();
      storage.reset(new std::max_align_t[(storage_size + sizeof(std::max_align_t) - 1) / sizeof(std::max_align_t)]);
    }
    void* s = storage.get();
    if (auto st = deserialize_cdr(t, m.data, m.size, s, scratch); !st) {
      failure = make_error(st.error().code, mcap_path + ": " + std::string(topic) + " #" + std::to_string(m.sequence) +
                                                ": " + st.error().message);
      return false;
    }
    const auto& h = *static_cast<const rt::msg::Header*>(s);
    const auto log_ns = m.log_time_ns;
    const std::int64_t off = static_cast<std::int64_t>(m.publish_time_ns) - static_cast<std::int64_t>(h.stamp_ns);
    if (topic == "rt/apace/vio/odometry") {
      log.odometry.push_back(odometry_of(*static_cast<const rt::msg::Odometry*>(s), log_ns));
    } else if (topic == rt::kGroundTruthTopic) {
      log.ground_truth.push_back(odometry_of(*static_cast<const rt::msg::Odometry*>(s), log_ns));
    } else if (topic == "rt/apace/planner/status") {
      const auto& p = *static_cast<const rt::msg::PlannerStatus*>(s);
      log.planner_status.push_back({h.stamp_ns, p.plan_id, p.goal_id, p.last_status, p.planning_time_s, p.plans,
                                    p.failures, p.deadline_misses});
    } else if (topic == "rt/apace/setpoint") {
      const auto& p = *static_cast<const rt::msg::Setpoint*>(s);
      log.setpoints.push_back({h.stamp_ns, h.seq, p.plan_id, p.mode, vec(p.position_m)});
      offset_sp = std::min(offset_sp, off);
    } else if (topic == "rt/apace/camera/frames") {
      log.camera_frames.push_back({h.stamp_ns, h.seq});
    } else if (topic == "rt/apace/goal") {
      const auto& g = *static_cast<const rt::msg::Goal*>(s);
      if (g.command == static_cast<std::uint8_t>(rt::msg::GoalCommand::kFlyTo)) log.goal_m = vec(g.position_m);
    }
    if (topic != "rt/apace/setpoint") offset_any = std::min(offset_any, off);
    return true;
  };
  const Status st = reader->scan(cb);
  if (!failure) return Unexpected<Error>{failure.error()};
  if (!st) return make_error(st.error().code, mcap_path + ": " + st.error().message);
  const std::int64_t off = offset_sp != std::numeric_limits<std::int64_t>::max() ? offset_sp : offset_any;
  log.realtime_minus_monotonic_ns = off == std::numeric_limits<std::int64_t>::max() ? 0 : off;
  for (auto* v : {&log.odometry, &log.ground_truth})
    for (auto& o : *v) o.receive_ns = static_cast<std::uint64_t>(static_cast<std::int64_t>(o.receive_ns) - log.realtime_minus_monotonic_ns);
  const auto by_stamp = [](const auto& a, const auto& b) { return a.stamp_ns < b.stamp_ns; };
  std::stable_sort(log.odometry.begin(), log.odometry.end(), by_stamp);
  std::stable_sort(log.ground_truth.begin(), log.ground_truth.end(), by_stamp);
  std::stable_sort(log.setpoints.begin(), log.setpoints.end(), [](const auto& a, const auto& b) { return a.seq < b.seq; });
  return log;
}

Stats stats_of(std::vector<double> v) {
  Stats s;
  s.count = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  const auto rank = [&](double q) {
    const auto k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
    return v[std::min(v.size() - 1, k == 0 ? 0 : k - 1)];
  };
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  double q = 0;
  for (double x : v) q += (x - s.mean) * (x - s.mean);
  s.stddev = std::sqrt(q / static_cast<double>(v.size()));
  s.p50 = rank(0.5), s.p99 = rank(0.99), s.max = v.back(), s.min = v.front();
  return s;
}

HilReport analyze_hil_log(const HilLog& log, const HilReportOptions& o) {
  HilReport r;
  r.deadline_s = o.deadline_s;
  r.nominal_setpoint_rate_hz = o.setpoint_rate_hz;
  const auto goal = o.goal_m ? o.goal_m : log.goal_m;
  r.have_goal = goal.has_value();
  if (goal) r.goal_m = *goal;

  // Estimator against the truth: equal stamp, else through the replayed frame's sequence number.
  std::unordered_map<std::uint64_t, const LogOdometry*> truth_by_stamp, truth_by_seq;
  for (const auto& g : log.ground_truth) truth_by_stamp[g.stamp_ns] = &g, truth_by_seq[g.seq] = &g;
  std::unordered_map<std::uint64_t, std::uint64_t> frame_seq_by_stamp;
  for (const auto& f : log.camera_frames) frame_seq_by_stamp[f.stamp_ns] = f.seq;
  r.odometry = log.odometry.size();
  double sq = 0, lost_run = 0;
  std::uint64_t prev_stamp = 0;
  bool prev_lost = false;
  const std::uint64_t t0 = log.odometry.empty() ? 0 : log.odometry.front().stamp_ns;
  for (const auto& e : log.odometry) {
    const LogOdometry* truth = nullptr;
    if (auto it = truth_by_stamp.find(e.stamp_ns); it != truth_by_stamp.end()) {
      truth = it->second;
    } else if (auto f = frame_seq_by_stamp.find(e.stamp_ns); f != frame_seq_by_stamp.end()) {
      if (auto g = truth_by_seq.find(f->second); g != truth_by_seq.end()) truth = g->second;
    }
    const bool lost = e.estimator_state == static_cast<std::uint8_t>(rt::msg::EstimatorState::kLost);
    // Lost time as in the evaluation: a lost estimate counts the time since the previous one.
    const double dt = prev_stamp ? static_cast<double>(e.stamp_ns - prev_stamp) * 1e-9 : 0.0;
    if (lost) {
      lost_run = prev_lost ? lost_run + dt : dt;
      r.lost_s += dt;
      r.max_lost_s = std::max(r.max_lost_s, lost_run);
    } else {
      lost_run = 0;
    }
    prev_stamp = e.stamp_ns, prev_lost = lost;
    r.estimate_path.push_back(e.p);
    if (!truth) continue;
    ErrorSample s;
    s.t_s = static_cast<double>(e.stamp_ns - t0) * 1e-9;
    s.p_est = e.p, s.p_true = truth->p, s.error_m = (e.p - truth->p).norm(), s.lost = lost;
    sq += s.error_m * s.error_m;
    r.errors.push_back(s);
  }
  r.matched = r.errors.size();
  std::vector<PoseSample> positions(r.errors.size());
  for (std::size_t k = 0; k < r.errors.size(); ++k) {
    positions[k].T_world_body_true.translation() = r.errors[k].p_true;
    positions[k].T_world_body_est.translation() = r.errors[k].p_est;
  }
  r.rpe_1m = relative_pose_error(positions, 1.0);
  r.rpe_5m = relative_pose_error(positions, 5.0);
  r.rpe_10m = relative_pose_error(positions, 10.0);
  if (r.matched > 0) {
    r.rmse_m = std::sqrt(sq / static_cast<double>(r.matched));
    r.goal_error_m = r.errors.back().error_m;
  }
  if (r.matched == 0) r.fail = true, r.fail_reason = "no_match";
  else if (r.goal_error_m > o.fail_goal_error_m) r.fail = true, r.fail_reason = "goal_error";
  else if (r.max_lost_s > o.fail_lost_s + 1e-9) r.fail = true, r.fail_reason = "lost";
  for (const auto& g : log.ground_truth) r.truth_path.push_back(g.p);
  r.final_true_to_goal_m = std::numeric_limits<double>::quiet_NaN();
  if (!log.ground_truth.empty()) {
    r.final_true_m = log.ground_truth.back().p;
    r.flight_s = static_cast<double>(log.ground_truth.back().stamp_ns - log.ground_truth.front().stamp_ns) * 1e-9;
    if (goal) {
      r.final_true_to_goal_m = (r.final_true_m - *goal).norm();
      r.reached_goal = r.final_true_to_goal_m <= o.goal_tolerance_m;
    }
  }

  // Plan attempts: the status whose attempt counter advanced, with a planning time (holds have none).
  std::map<std::uint32_t, std::uint64_t> first_setpoint_of_plan;
  for (const auto& s : log.setpoints) {
    r.setpoint_path.push_back(s.p);
    if (s.mode == static_cast<std::uint8_t>(rt::msg::SetpointMode::kHolding)) ++r.setpoints_holding;
    if (s.mode == static_cast<std::uint8_t>(rt::msg::SetpointMode::kIdle)) ++r.setpoints_idle;
    if (s.mode == static_cast<std::uint8_t>(rt::msg::SetpointMode::kTracking) && s.plan_id != 0)
      first_setpoint_of_plan.emplace(s.plan_id, s.stamp_ns);
  }
  std::uint64_t prev_plans = 0;
  std::vector<double> latency, to_setpoint;
  std::vector<const LogOdometry*> by_receive;
  for (const auto& e : log.odometry) by_receive.push_back(&e);
  std::stable_sort(by_receive.begin(), by_receive.end(),
                   [](const LogOdometry* a, const LogOdometry* b) { return a->receive_ns < b->receive_ns; });
  for (const auto& p : log.planner_status) {
    r.planner_reported_deadline_misses = std::max(r.planner_reported_deadline_misses, p.deadline_misses);
    if (p.plans <= prev_plans) continue;
    if (p.plans > prev_plans + 1 && prev_plans > 0) r.plan_statuses_missing += p.plans - prev_plans - 1;
    prev_plans = p.plans;
    if (!(p.planning_time_s > 0)) continue;
    ++r.plan_attempts;
    r.plan_times.push_back(p.planning_time_s);
    if (p.planning_time_s > o.deadline_s) ++r.deadline_misses;
    if (p.last_status != 0) {
      ++r.plan_failures;
      continue;
    }
    const auto sp = first_setpoint_of_plan.find(p.plan_id);
    if (sp == first_setpoint_of_plan.end()) continue;
    const double start = static_cast<double>(p.stamp_ns) - p.planning_time_s * 1e9;
    const auto after = std::upper_bound(by_receive.begin(), by_receive.end(), start,
                                        [](double t, const LogOdometry* e) { return t < static_cast<double>(e->receive_ns); });
    if (after == by_receive.begin()) continue;
    // The newest estimate by its camera stamp among those received before the start.
    const LogOdometry* newest = nullptr;
    for (auto it = by_receive.begin(); it != after; ++it)
      if (!newest || (*it)->stamp_ns > newest->stamp_ns) newest = *it;
    latency.push_back((static_cast<double>(sp->second) - static_cast<double>(newest->stamp_ns)) * 1e-9);
    to_setpoint.push_back((static_cast<double>(sp->second) - static_cast<double>(p.stamp_ns)) * 1e-9);
  }
  r.plan_time_s = stats_of(r.plan_times);
  r.latency_s = stats_of(latency);
  r.plan_to_setpoint_s = stats_of(to_setpoint);
  std::vector<double> vo;
  for (const auto& e : log.odometry)
    vo.push_back((static_cast<double>(e.receive_ns) - static_cast<double>(e.stamp_ns)) * 1e-9);
  r.vo_latency_s = stats_of(vo);

  // Setpoint rate and jitter (intervals of consecutive header stamps, in sequence order).
  r.setpoints = log.setpoints.size();
  std::vector<double> dev;
  const double period = 1.0 / o.setpoint_rate_hz;
  for (std::size_t i = 1; i < log.setpoints.size(); ++i) {
    const double d = (static_cast<double>(log.setpoints[i].stamp_ns) - static_cast<double>(log.setpoints[i - 1].stamp_ns)) * 1e-9;
    r.setpoint_intervals.push_back(d);
    dev.push_back(std::abs(d - period));
  }
  r.setpoint_interval_s = stats_of(r.setpoint_intervals);
  r.setpoint_jitter_p99_s = stats_of(dev).p99;
  if (log.setpoints.size() > 1) {
    const double span = static_cast<double>(log.setpoints.back().stamp_ns - log.setpoints.front().stamp_ns) * 1e-9;
    if (span > 0) r.setpoint_rate_hz = static_cast<double>(log.setpoints.size() - 1) / span;
  }
  return r;
}

}  // namespace apace::hil

#include "apace/app/profile.hpp"

#include <sys/resource.h>
#include <sys/utsname.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <fstream>
#include <numeric>
#include <sstream>
#include <thread>

namespace apace {

double thread_cpu_s() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

namespace {

double peak_rss_mb() noexcept {
  rusage ru{};
  if (::getrusage(RUSAGE_SELF, &ru) != 0) return 0.0;
  return static_cast<double>(ru.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

void write_percentiles(JsonWriter& json, std::string_view key, const std::vector<double>& values) {
  const Percentiles p = percentiles(values);
  json.key(key).begin_object();
  json.field("p50", p.p50).field("p90", p.p90).field("p99", p.p99).field("max", p.max).field("mean", p.mean);
  json.end_object();
}

}  // namespace

Percentiles percentiles(std::vector<double> v) {
  Percentiles p;
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  const auto rank = [&](double q) {
    const auto k = static_cast<size_t>(std::ceil(q * static_cast<double>(v.size())));
    return v[std::min(v.size() - 1, k == 0 ? 0 : k - 1)];
  };
  p.p50 = rank(0.50);
  p.p90 = rank(0.90);
  p.p99 = rank(0.99);
  p.max = v.back();
  p.mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  return p;
}

void PlannerProfile::add(const PlanResult& result, double cpu_s) {
  const PlanSummary& s = result.summary;
  plan_ms.push_back(s.planning_time_s * 1e3);
  cpu_ms.push_back(cpu_s * 1e3);
  if (!result.ok()) {
    ++failed;
    const std::string why(s.status == ErrorCode::kOk ? "no_trajectory" : error_name(s.status));
    auto f = std::find_if(failed_by_status.begin(), failed_by_status.end(), [&](const auto& x) { return x.first == why; });
    if (f == failed_by_status.end()) {
      failed_by_status.emplace_back(why, 1);
    } else {
      ++f->second;
    }
  }
  if (s.planning_time_s > deadline_s) ++deadline_misses;
  for (const StageSummary& st : s.stages) {
    auto it = std::find_if(stages.begin(), stages.end(), [&](const StageSamples& x) { return x.name == st.name; });
    if (it == stages.end()) {
      stages.push_back(StageSamples{st.name, {}, {}});
      it = stages.end() - 1;
    }
    it->time_ms.push_back(st.time_s * 1e3);
    it->iterations.push_back(static_cast<double>(st.iterations));
  }
}

PlannerProfile profile_planner(Planner& planner, const PlanRequest& request, int plans, double deadline_s) {
  return profile_planner(planner, std::vector<PlanRequest>{request}, plans, deadline_s);
}

PlannerProfile profile_planner(Planner& planner, const std::vector<PlanRequest>& requests, int plans,
                               double deadline_s, bool check_requests) {
  PlannerProfile profile;
  profile.planner = std::string(planner.name());
  profile.deadline_s = deadline_s;
  if (requests.empty()) return profile;
  profile.plan_ms.reserve(static_cast<size_t>(plans));
  profile.cpu_ms.reserve(static_cast<size_t>(plans));
  (void)planner.plan(requests.front());  // warm-up: page faults and cold caches are start-up costs
  std::vector<const PlanRequest*> timed;
  for (std::size_t i = 0; i < requests.size(); ++i) {
    if (!check_requests) {
      timed.push_back(&requests[i]);
      continue;
    }
    const PlanResult r = planner.plan(requests[i]);
    if (r.ok()) {
      timed.push_back(&requests[i]);
      continue;
    }
    FailedRequest f;
    f.request = static_cast<int>(i);
    f.status = r.summary.status == ErrorCode::kOk ? "no_trajectory" : std::string(error_name(r.summary.status));
    f.message = r.summary.message;
    f.start_position_m = requests[i].start.position_m;
    f.start_velocity_mps = requests[i].start.velocity_mps;
    f.start_acceleration_mps2 = requests[i].start.acceleration_mps2;
    f.goal_distance_m = (requests[i].goal_m - requests[i].start.position_m).norm();
    profile.failed_requests.push_back(std::move(f));
  }
  profile.checked = check_requests;
  profile.timed_requests = static_cast<int>(timed.size());
  for (int i = 0; i < plans && !timed.empty(); ++i) {
    const PlanRequest& request = *timed[static_cast<size_t>(i) % timed.size()];
    const double cpu0 = thread_cpu_s();
    const PlanResult r = planner.plan(request);
    profile.add(r, thread_cpu_s() - cpu0);
  }
  profile.peak_rss_mb = peak_rss_mb();
  return profile;
}

MachineInfo machine_info() {
  MachineInfo m;
  utsname u{};
  if (::uname(&u) == 0) m.arch = u.machine;
  m.cpus = static_cast<int>(std::thread::hardware_concurrency());
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line;
  while (std::getline(cpuinfo, line)) {
    // x86 says "model name"; arm64 kernels give only "CPU part", qemu-user shows the host's.
    if (line.rfind("model name", 0) == 0 || line.rfind("Model", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) m.cpu_model = line.substr(line.find_first_not_of(" \t", colon + 1));
      break;
    }
  }
  return m;
}

void write_profile_json(JsonWriter& json, const MachineInfo& machine, const std::string& scenario,
                        const std::vector<PlannerProfile>& profiles) {
  ProfileSource source;
  source.path = scenario;
  write_profile_json(json, machine, scenario, source, profiles);
}

void write_profile_json(JsonWriter& json, const MachineInfo& machine, const std::string& scenario,
                        const ProfileSource& source, const std::vector<PlannerProfile>& profiles) {
  json.begin_object();
  json.key("machine").begin_object();
  json.field("arch", machine.arch).field("cpus", machine.cpus).field("cpu_model", machine.cpu_model);
  json.end_object();
  json.field("scenario", scenario);
  json.key("source").begin_object();
  json.field("kind", source.kind).field(source.kind == "log" ? "log" : "scenario", source.path);
  json.field("requests", source.requests);
  if (source.kind == "log") {
    json.field("odometry_topic", source.odometry_topic).field("request_times", source.times);
    json.field("goal", source.goal).field("flight_s", source.flight_s);
    int from[3] = {0, 0, 0};
    for (const std::string& s : source.request_start) ++from[s == "trajectory" ? 0 : s == "restart" ? 1 : 2];
    json.key("start_from").begin_object();
    json.field("trajectory", from[0]).field("restart", from[1]).field("odometry", from[2]);
    json.end_object();
  }
  json.end_object();
  json.key("planners").begin_array();
  for (const PlannerProfile& p : profiles) {
    json.begin_object();
    json.field("planner", p.planner);
    json.field("plans", static_cast<int>(p.plan_ms.size()));
    json.field("deadline_s", p.deadline_s);
    json.field("failed", p.failed);
    json.key("failed_by_status").begin_object();
    for (const auto& [why, n] : p.failed_by_status) json.field(why, n);
    json.end_object();
    json.field("deadline_misses", p.deadline_misses);
    write_percentiles(json, "plan_time_ms", p.plan_ms);
    write_percentiles(json, "cpu_time_ms", p.cpu_ms);
    json.key("stages").begin_object();
    for (const StageSamples& st : p.stages) {
      json.key(st.name).begin_object();
      write_percentiles(json, "time_ms", st.time_ms);
      write_percentiles(json, "iterations", st.iterations);
      json.end_object();
    }
    json.end_object();
    json.field("peak_rss_mb", p.peak_rss_mb);
    if (p.checked) {
      json.field("timed_requests", p.timed_requests);
      json.key("failed_requests").begin_array();
      const auto vec = [&](std::string_view key, const Eigen::Vector3d& v) {
        json.key(key).begin_array();
        for (int d = 0; d < 3; ++d) json.value(v[d]);
        json.end_array();
      };
      for (const FailedRequest& f : p.failed_requests) {
        const auto i = static_cast<std::size_t>(f.request);
        json.begin_object();
        json.field("request", f.request);
        if (i < source.request_time_s.size()) json.field("time_s", source.request_time_s[i]);
        if (i < source.request_start.size()) json.field("start_from", source.request_start[i]);
        if (i < source.request_logged_status.size()) {
          const int st = source.request_logged_status[i];
          json.field("logged_status", st < 0 ? std::string("unknown") : std::string(error_name(static_cast<ErrorCode>(st))));
        }
        json.field("status", f.status).field("message", f.message);
        vec("start_position_m", f.start_position_m);
        vec("start_velocity_mps", f.start_velocity_mps);
        vec("start_acceleration_mps2", f.start_acceleration_mps2);
        json.field("start_speed_mps", f.start_velocity_mps.norm());
        json.field("goal_distance_m", f.goal_distance_m);
        json.end_object();
      }
      json.end_array();
    }
    json.end_object();
  }
  json.end_array();
  json.end_object();
}

std::string profile_samples_csv(const std::vector<PlannerProfile>& profiles) {
  std::ostringstream os;
  os.precision(9);
  os << "planner,stage,time_ms\n";
  for (const PlannerProfile& p : profiles) {
    for (const double ms : p.plan_ms) os << p.planner << ",plan," << ms << "\n";
    for (const StageSamples& st : p.stages) {
      for (const double ms : st.time_ms) os << p.planner << "," << st.name << "," << ms << "\n";
    }
  }
  return os.str();
}

Result<std::vector<FigureComparison>> compare_profiles(const std::string& base_json, const std::string& current_json,
                                                       double threshold) {
  YAML::Node base, current;
  try {  // yaml-cpp reports malformed input by exception; nothing here is real-time
    base = YAML::Load(base_json);
    current = YAML::Load(current_json);
  } catch (const YAML::Exception& e) {
    return make_error(ErrorCode::kParseError, std::string("profile JSON: ") + e.what());
  }
  if (!base["planners"].IsSequence() || !current["planners"].IsSequence()) {
    return make_error(ErrorCode::kParseError, "profile JSON: no \"planners\" array");
  }
  struct Figure {
    const char* group;
    const char* stat;
    bool judged;
  };
  static constexpr Figure kFigures[] = {{"plan_time_ms", "p50", true},  {"plan_time_ms", "p90", true},
                                        {"plan_time_ms", "p99", true},  {"plan_time_ms", "max", false},
                                        {"cpu_time_ms", "p50", true},   {"cpu_time_ms", "p99", false}};
  std::vector<FigureComparison> out;
  int common = 0;
  try {
  for (const YAML::Node& c : current["planners"]) {
    if (!c["planner"]) continue;
    const std::string name = c["planner"].as<std::string>("");
    YAML::Node b;
    for (const YAML::Node& x : base["planners"]) {
      if (x["planner"] && x["planner"].as<std::string>("") == name) b = x;
    }
    if (!b) continue;
    ++common;
    for (const Figure& f : kFigures) {
      const YAML::Node bv = b[f.group][f.stat], cv = c[f.group][f.stat];
      if (!bv || !cv || !bv.IsScalar() || !cv.IsScalar()) {
        return make_error(ErrorCode::kParseError, "profile JSON: planner " + name + " lacks " + f.group + "." + f.stat);
      }
      FigureComparison fc;
      fc.figure = name + " " + f.group + "." + f.stat;
      fc.base = bv.as<double>(0.0);
      fc.current = cv.as<double>(0.0);
      fc.ratio = fc.base > 0.0 ? fc.current / fc.base : (fc.current > 0.0 ? INFINITY : 1.0);
      fc.judged = f.judged;
      fc.regressed = f.judged && fc.ratio > 1.0 + threshold;
      out.push_back(fc);
    }
  }
  } catch (const YAML::Exception& e) {
    return make_error(ErrorCode::kParseError, std::string("profile JSON: ") + e.what());
  }
  if (common == 0) return make_error(ErrorCode::kInvalidArgument, "profile JSON: no planner in common with the baseline");
  return out;
}

}  // namespace apace

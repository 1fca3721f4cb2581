// apace-goal: sends one goal (fly to a position) or a hold / land command on rt/apace/goal.
//   apace-goal --config FILE (--goal X,Y,Z | --hold | --land) [--id N] [--domain N] [--wait S] [--linger S]
// Waits up to --wait seconds (default 5) for the planner's reader, writes the goal (reliable,
// transient local) and re-sends it every 0.25 s until the planner's status names its goal id
// (an application-level acknowledgement: over shared memory a sample written right after
// discovery matched can precede iceoryx's own connection), then keeps the writer alive
// --linger seconds (default 0) so a planner that restarts meanwhile still receives it.
// Exit 0 when the planner took the goal, 1 when no planner matched or took it, 2 bad usage.
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <thread>

#include "apace/app/cli.hpp"
#include "apace/rt/process_common.hpp"

namespace {
constexpr const char* kUsage =
    "usage: apace-goal --config FILE (--goal X,Y,Z | --hold | --land) [--id N] [--domain N] [--wait S] [--linger S]\n"
    "  --goal X,Y,Z   fly to this position (ENU map frame, metres)\n"
    "  --hold         hold the current position\n"
    "  --land         land: the flight state machine enters land (the planner holds, the autopilot lands)\n"
    "  --id N         goal id (default: milliseconds of CLOCK_REALTIME modulo 2^31, so each call differs)\n"
    "  --wait S       seconds to wait for the planner to match (default 5)\n"
    "  --linger S     seconds to keep the goal available after it was acknowledged (default 0)\n"
    "Exit 0 when acknowledged, 1 when no planner matched or acknowledged, 2 for bad usage.\n";

int usage_error(const std::string& m) {
  std::cerr << "apace-goal: " << m << "\n";
  return 2;
}
bool parse_double(const std::string& s, double* v) {
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end != s.c_str() && *end == '\0';
}
constexpr std::string_view kName = "apace-goal";

struct GoalOptions {
  apace::rt::CommonOptions common;
  apace::rt::msg::Goal goal{};
  double wait_s = 5.0, linger_s = 0.0;
};

// The goal from --goal / --hold / --land and --id; an error text ("" when fine).
std::string parse_goal(const apace::CliArgs& args, apace::rt::msg::Goal& goal) {
  using apace::rt::msg::GoalCommand;
  const int modes = (args.get("--goal") ? 1 : 0) + (args.has("--hold") ? 1 : 0) + (args.has("--land") ? 1 : 0);
  if (modes != 1) return "exactly one of --goal X,Y,Z, --hold, --land is required";
  goal.command = static_cast<std::uint8_t>(args.has("--hold")   ? GoalCommand::kHold
                                           : args.has("--land") ? GoalCommand::kLand
                                                                : GoalCommand::kFlyTo);
  if (const auto g = args.get("--goal")) {
    std::stringstream ss(*g);
    std::string part;
    int i = 0;
    while (std::getline(ss, part, ',')) {
      if (i >= 3 || !parse_double(part, &goal.position_m[i])) return "--goal: expected X,Y,Z, got '" + *g + "'";
      ++i;
    }
    if (i != 3) return "--goal: expected X,Y,Z, got '" + *g + "'";
  }
  goal.goal_id = static_cast<std::uint32_t>(
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count() %
      2147483647);
  double v = 0.0;
  if (const auto id = args.get("--id")) {
    if (!parse_double(*id, &v) || v < 1 || v > 4294967295.0) return "--id: integer >= 1";
    goal.goal_id = static_cast<std::uint32_t>(v);
  }
  apace::rt::stamp(goal.header, apace::rt::msg::kFrameMapEnu, 1, apace::rt::monotonic_ns());
  if (apace::rt::check(goal) != apace::rt::Rejection::kNone) return "goal has non-finite values";
  return "";
}

// Everything from the command line; an error text ("" when fine).
std::string parse_options(const apace::CliArgs& args, GoalOptions& o) {
  if (!args.positional.empty()) return "unexpected argument '" + args.positional.front() + "'";
  const auto config = args.get("--config");
  if (!config) return "--config FILE is required (see --help)";
  o.common.config_path = *config;
  if (auto e = parse_goal(args, o.goal); !e.empty()) return e;
  double v = 0.0;
  if (const auto w = args.get("--wait")) {
    if (!parse_double(*w, &v) || v < 0 || v > 3600) return "--wait: seconds in [0, 3600]";
    o.wait_s = v;
  }
  if (const auto l = args.get("--linger")) {
    if (!parse_double(*l, &v) || v < 0 || v > 86400) return "--linger: seconds in [0, 86400]";
    o.linger_s = v;
  }
  if (const auto d = args.get("--domain")) {
    if (!parse_double(*d, &v) || v < 0 || v > 230 || v != static_cast<int>(v)) return "--domain: integer in [0, 230]";
    o.common.domain_override = static_cast<int>(v);
  }
  return "";
}

// Writes the goal every 0.25 s until the planner's status names it; true when it did in time.
bool send_until_taken(apace::rt::Writer<apace::rt::msg::Goal>& writer,
                      apace::rt::Reader<apace::rt::msg::PlannerStatus>& status_reader, apace::rt::msg::Goal& goal,
                      double wait_s) {
  using namespace apace::rt;
  auto next_send = std::chrono::steady_clock::now();
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::duration<double>(std::max(wait_s, 1.0));
  while (std::chrono::steady_clock::now() < give_up) {
    if (std::chrono::steady_clock::now() >= next_send) {
      goal.header.stamp_ns = monotonic_ns();
      if (auto w = writer.write(goal); !w) {
        log_line(kName, "error", describe(w.error()));
        return false;
      }
      next_send += std::chrono::milliseconds(250);
    }
    msg::PlannerStatus st{};
    for (;;) {
      auto r = status_reader.take(st);
      if (!r || !*r) break;
      if (st.goal_id == goal.goal_id) return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  log_line(kName, "error", "the planner did not report goal " + std::to_string(goal.goal_id) + " within " +
                               std::to_string(std::max(wait_s, 1.0)) + " s");
  return false;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace apace;
  using namespace apace::rt;
  const CliSpec spec{"apace-goal", kUsage, {"--config", "--goal", "--id", "--domain", "--wait", "--linger"},
                     {"--hold", "--land"}};
  int code = 0;
  const auto args = parse_cli(argc, argv, spec, &code);
  if (!args) return code;
  GoalOptions o;
  if (auto e = parse_options(*args, o); !e.empty()) return usage_error(e);
  auto cfg = load_with_overrides(o.common);
  if (!cfg) return usage_error(cfg.error().message);
  auto transport = open_transport(kName, *cfg);
  if (log_failure(kName, transport)) return 1;
  auto topic = Topic<msg::Goal>::create(transport->participant);
  if (!topic) return usage_error(topic.error().message);
  auto writer = Writer<msg::Goal>::create(transport->participant, *topic);
  if (!writer) return usage_error(writer.error().message);
  auto status_topic = Topic<msg::PlannerStatus>::create(transport->participant);
  if (!status_topic) return usage_error(status_topic.error().message);
  auto status_reader = Reader<msg::PlannerStatus>::create(transport->participant, *status_topic);
  if (!status_reader) return usage_error(status_reader.error().message);
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.wait_s);
  while (writer->matched_readers() == 0 && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  if (writer->matched_readers() == 0) {
    log_line(kName, "error", "no planner subscribed to rt/apace/goal within " + std::to_string(o.wait_s) + " s");
    return 1;
  }
  if (!send_until_taken(*writer, *status_reader, o.goal, o.wait_s)) return 1;
  log_line(kName, "info", "goal " + std::to_string(o.goal.goal_id) + " taken by the planner");
  if (o.linger_s > 0) std::this_thread::sleep_for(std::chrono::duration<double>(o.linger_s));
  return 0;
}

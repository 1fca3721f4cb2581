// Integration (label integration): the flight state machine inside apace-planner, through
// real processes over loopback UDP. The test is the estimator (odometry = the last setpoint,
// tracking or lost as the test says) and the operator (apace-goal). Checks the published
// rt/apace/flight_state and the planner's log line of each transition:
//   offboard --goal--> tracking --hold (apace-goal --hold)--> hold --goal--> tracking
//   --estimator lost--> hold --estimator back + goal--> tracking --land (apace-goal --land)--> land
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "apace/guidance/flight_state.hpp"
#include "rt_observer.hpp"

namespace apace::rt::testing {
namespace {

using guidance::FlightState;
using guidance::TransitionReason;

class Estimator {
 public:
  Estimator(std::uint32_t domain) {
    auto p = Participant::create({domain, udp_config()});
    if (!p) {
      ADD_FAILURE() << p.error().message;
      return;
    }
    p_ = std::move(*p);
    odom_topic_ = must(Topic<msg::Odometry>::create(p_));
    sp_topic_ = must(Topic<msg::Setpoint>::create(p_));
    fs_topic_ = must(Topic<msg::FlightState>::create(p_));
    ap_topic_ = must(Topic<msg::AutopilotStatus>::create(p_));
    ap_writer_ = must(Writer<msg::AutopilotStatus>::create(p_, ap_topic_));
    odom_writer_ = must(Writer<msg::Odometry>::create(p_, odom_topic_));
    sp_reader_ = must(Reader<msg::Setpoint>::create(p_, sp_topic_));
    fs_reader_ = must(Reader<msg::FlightState>::create(p_, fs_topic_));
    position_[0] = -9.0, position_[1] = 0.0, position_[2] = 1.3;  // paper_room start
    ok_ = true;
  }
  bool ok() const { return ok_; }
  msg::EstimatorState state = msg::EstimatorState::kTracking;
  // Plays apace-setpoint's autopilot link when set: rt/apace/autopilot/status with each step,
  // last heard now while `autopilot_heard` (frozen after: the autopilot went silent).
  bool publish_autopilot = false;
  bool autopilot_heard = true;
  msg::AutopilotStatus autopilot{};

  // Publishes odometry every 20 ms (at the last setpoint: perfect tracking) until pred() or timeout.
  template <class Pred>
  bool run_until(Pred&& pred, double timeout_s) {
    const std::uint64_t end = monotonic_ns() + static_cast<std::uint64_t>(timeout_s * 1e9);
    while (monotonic_ns() < end) {
      step();
      if (pred()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return pred();
  }
  void step() {
    msg::Setpoint sp{};
    for (;;) {
      auto r = sp_reader_.take(sp);
      if (!r || !*r) break;
      if (check(sp) != Rejection::kNone) continue;
      if (have_sp_) {
        double d2 = 0;
        for (int d = 0; d < 3; ++d) d2 += (sp.position_m[d] - last_sp_.position_m[d]) * (sp.position_m[d] - last_sp_.position_m[d]);
        // A jump is what flying between the two stamps cannot explain (3 m/s is above the
        // scenario's v_max): a loaded machine may skip setpoint periods, which is no jump.
        const double dt_s = static_cast<double>(sp.header.stamp_ns - last_sp_.header.stamp_ns) * 1e-9;
        max_step_m_ = std::max(max_step_m_, std::sqrt(d2) - 3.0 * std::max(dt_s, 0.0));
      }
      last_sp_ = sp;
      have_sp_ = true;
      for (int d = 0; d < 3; ++d) position_[d] = sp.position_m[d];
    }
    msg::FlightState fs{};
    for (;;) {
      auto r = fs_reader_.take(fs);
      if (!r || !*r) break;
      if (check(fs) == Rejection::kNone) flight_ = fs, have_flight_ = true;
    }
    msg::Odometry o{};
    stamp(o.header, msg::kFrameMapEnu, ++seq_, monotonic_ns());
    for (int d = 0; d < 3; ++d) o.position_m[d] = position_[d];
    o.orientation_xyzw[3] = 1.0;
    o.estimator_state = static_cast<std::uint8_t>(state);
    o.source = static_cast<std::uint8_t>(msg::OdometrySource::kSimulated);
    EXPECT_TRUE(odom_writer_.write(o));
    if (publish_autopilot) {
      stamp(autopilot.header, msg::kFrameMapEnu, ++ap_seq_, monotonic_ns());
      if (autopilot_heard) autopilot.last_heard_ns = monotonic_ns();
      EXPECT_TRUE(ap_writer_.write(autopilot));
    }
  }
  bool in(FlightState s) const { return have_flight_ && flight_.state == static_cast<std::uint8_t>(s); }
  const msg::FlightState& flight() const { return flight_; }
  bool have_setpoint() const { return have_sp_; }
  const msg::Setpoint& setpoint() const { return last_sp_; }
  double max_step_m() const { return max_step_m_; }

 private:
  bool ok_ = false;
  Participant p_;
  Topic<msg::Odometry> odom_topic_;
  Topic<msg::Setpoint> sp_topic_;
  Topic<msg::FlightState> fs_topic_;
  Topic<msg::AutopilotStatus> ap_topic_;
  Writer<msg::AutopilotStatus> ap_writer_;
  std::uint64_t ap_seq_ = 0;
  Writer<msg::Odometry> odom_writer_;
  Reader<msg::Setpoint> sp_reader_;
  Reader<msg::FlightState> fs_reader_;
  msg::Setpoint last_sp_{};
  msg::FlightState flight_{};
  bool have_sp_ = false, have_flight_ = false;
  double position_[3];
  double max_step_m_ = 0.0;
  std::uint64_t seq_ = 0;
};

std::string transition_line(FlightState from, FlightState to, TransitionReason why) {
  return "flight state " + std::string(state_name(from)) + " -> " + std::string(state_name(to)) + " (reason " +
         std::string(reason_name(why)) + ")";
}

TEST(RtFlightStateProcess, GoalsCommandsAndEstimatorLoss) {
  ProcessHarness h;
  const std::uint32_t domain = test_domain(11);
  const std::string cfg =
      h.write_config(domain, "flight:\n  estimator_timeout_s: 0.3\n  estimator_land_after_s: 30.0\n");
  Estimator est(domain);
  ASSERT_TRUE(est.ok());
  const std::vector<std::string> args{"--config", cfg, "--duration", "90"};
  const pid_t planner = h.start("apace-planner", args);
  h.start("apace-setpoint", args);
  const std::string dom = std::to_string(domain);

  // Runs apace-goal with `what` while the estimator keeps publishing; its exit status.
  auto goal = [&](const std::vector<std::string>& what) {
    std::vector<std::string> a{"--config", cfg, "--domain", dom, "--wait", "10"};
    a.insert(a.end(), what.begin(), what.end());
    const pid_t g = h.start("apace-goal", a);
    est.run_until([&] { return !h.running(g); }, 15.0);
    return h.stop(g);
  };
  // Log lines leave from the planner's log drain (rt_log.hpp) a little after the transition.
  auto logged = [&](pid_t pid, const std::string& line) {
    return est.run_until([&] { return h.log_of(pid).find(line) != std::string::npos; }, 2.0);
  };
  auto expect_state = [&](FlightState from, FlightState to, TransitionReason why, double timeout_s) {
    ASSERT_TRUE(est.run_until([&] { return est.in(to) && est.flight().reason == static_cast<std::uint8_t>(why); },
                              timeout_s))
        << "waiting for " << transition_line(from, to, why) << "; last state " << int(est.flight().state) << "\n"
        << h.all_logs();
    EXPECT_EQ(est.flight().previous_state, static_cast<std::uint8_t>(from));
    EXPECT_FALSE(est.flight().link_configured);
    EXPECT_TRUE(logged(planner, transition_line(from, to, why))) << h.log_of(planner);
  };

  // No link configured: the estimator tracking is all idle -> ready -> offboard needs.
  expect_state(FlightState::kReady, FlightState::kOffboard, TransitionReason::kOffboardEngaged, 15.0);
  EXPECT_TRUE(logged(planner, transition_line(FlightState::kIdle, FlightState::kReady, TransitionReason::kPreflightOk)));

  ASSERT_EQ(goal({"--goal", "9,0,1.3", "--id", "1"}), 0) << h.all_logs();
  expect_state(FlightState::kOffboard, FlightState::kTracking, TransitionReason::kGoal, 15.0);
  ASSERT_TRUE(est.run_until([&] { return est.have_setpoint() && est.setpoint().position_m[0] > -8.8; }, 10.0))
      << "setpoints did not move towards the goal\n" << h.all_logs();

  // Hold command: hold, and the setpoints stop (hold trajectory: zero velocity).
  ASSERT_EQ(goal({"--hold", "--id", "2"}), 0) << h.all_logs();
  expect_state(FlightState::kTracking, FlightState::kHold, TransitionReason::kHoldCommand, 5.0);
  ASSERT_TRUE(est.run_until(
      [&] {
        const auto& v = est.setpoint().velocity_mps;
        return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) < 1e-9;
      },
      3.0))
      << "setpoints kept moving in hold\n" << h.all_logs();

  ASSERT_EQ(goal({"--goal", "9,0,1.3", "--id", "3"}), 0) << h.all_logs();
  expect_state(FlightState::kHold, FlightState::kTracking, TransitionReason::kGoal, 15.0);

  // The estimator loses tracking: failsafe hold (not land: estimator_land_after_s is long here).
  est.state = msg::EstimatorState::kLost;
  expect_state(FlightState::kTracking, FlightState::kHold, TransitionReason::kEstimatorLost, 5.0);
  est.state = msg::EstimatorState::kTracking;
  est.run_until([] { return false; }, 0.5);
  EXPECT_TRUE(est.in(FlightState::kHold)) << "a recovered estimator alone does not resume the flight";

  ASSERT_EQ(goal({"--goal", "9,0,1.3", "--id", "4"}), 0) << h.all_logs();
  expect_state(FlightState::kHold, FlightState::kTracking, TransitionReason::kGoal, 15.0);
  ASSERT_EQ(goal({"--land", "--id", "5"}), 0) << h.all_logs();
  expect_state(FlightState::kTracking, FlightState::kLand, TransitionReason::kLandCommand, 5.0);
  est.run_until([] { return false; }, 0.3);
  // Holds start where the setpoints are: no step between consecutive setpoints at any transition.
  EXPECT_LT(est.max_step_m(), 0.1) << h.all_logs();
  EXPECT_EQ(h.stop(planner), 0) << h.all_logs();
}

// flight.autopilot_link: autopilot_status: the machine follows what the link reports
// (PX4-style: armed and offboard known): no arm, no ready; offboard engages on the autopilot's
// word; the autopilot going silent while airborne is the link-loss failsafe (land).
TEST(RtFlightStateProcess, AutopilotStatusDrivesArmOffboardAndLinkLoss) {
  ProcessHarness h;
  const std::uint32_t domain = test_domain(12);
  const std::string cfg = h.write_config(
      domain, "flight:\n  autopilot_link: autopilot_status\n  link_timeout_s: 0.5\n  estimator_timeout_s: 0.3\n");
  Estimator est(domain);
  ASSERT_TRUE(est.ok());
  est.publish_autopilot = true;
  est.autopilot.header.version = msg::kVersion;
  est.autopilot.link = 2;        // px4
  est.autopilot.link_state = 1;  // connected
  est.autopilot.state_known = true;
  const pid_t planner = h.start("apace-planner", {"--config", cfg, "--duration", "60"});
  auto wait_state = [&](FlightState to, TransitionReason why, double timeout_s) {
    return est.run_until([&] { return est.in(to) && est.flight().reason == static_cast<std::uint8_t>(why); },
                         timeout_s);
  };
  // Disarmed: the machine stays idle however long the estimator tracks.
  est.run_until([] { return false; }, 1.5);
  EXPECT_TRUE(est.in(FlightState::kIdle)) << h.all_logs();
  EXPECT_TRUE(est.flight().link_configured);

  est.autopilot.armed = true;
  ASSERT_TRUE(wait_state(FlightState::kReady, TransitionReason::kPreflightOk, 15.0)) << h.all_logs();
  est.run_until([] { return false; }, 0.5);
  EXPECT_TRUE(est.in(FlightState::kReady)) << "offboard engaged before the autopilot said so";
  est.autopilot.offboard = true;
  ASSERT_TRUE(wait_state(FlightState::kOffboard, TransitionReason::kOffboardEngaged, 10.0)) << h.all_logs();

  // The autopilot goes silent (status keeps coming, its last_heard_ns stops).
  est.autopilot_heard = false;
  const std::uint64_t silent_ns = monotonic_ns();
  ASSERT_TRUE(wait_state(FlightState::kLand, TransitionReason::kLinkLost, 10.0)) << h.all_logs();
  const double after_s = static_cast<double>(monotonic_ns() - silent_ns) * 1e-9;
  EXPECT_GE(after_s, 0.4) << "link lost before link_timeout_s";
  EXPECT_TRUE(est.run_until(
      [&] { return h.log_of(planner).find("flight state offboard -> land (reason link_lost)") != std::string::npos; }, 2.0))
      << h.log_of(planner);
  EXPECT_EQ(h.stop(planner), 0) << h.all_logs();
}

}  // namespace
}  // namespace apace::rt::testing

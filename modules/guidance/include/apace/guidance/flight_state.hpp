#pragma once
// The flight state machine: idle -> ready -> offboard -> tracking -> hold -> land, driven by
// goal commands and the autopilot's state, with failsafes on autopilot link loss, estimator
// loss and planner failure. Pure logic (no DDS, no clock of its own, no allocation): the
// caller feeds inputs with a monotonic time and logs each returned transition with its reason.
//
// apace-planner runs it (flight: in config/rt.yaml). With flight.autopilot_link: none the
// autopilot inputs are "connected, armed, offboard, airborne"; with autopilot_status they come
// from rt/apace/autopilot/status (apace-setpoint's link, autopilot_inputs.hpp).
#include <cstdint>
#include <string_view>

namespace apace::guidance {

enum class FlightState : std::uint8_t { kIdle, kReady, kOffboard, kTracking, kHold, kLand };

enum class TransitionReason : std::uint8_t {
  kNone,
  kPreflightOk,        // idle -> ready: link, estimator, armed
  kOffboardEngaged,    // ready -> offboard: the autopilot accepted offboard control
  kGoal,               // offboard/hold -> tracking: a goal with a valid trajectory
  kGoalReached,        // tracking -> hold
  kHoldCommand,        // tracking -> hold
  kLandCommand,        // airborne -> land
  kPlannerFailure,     // tracking -> hold (failsafe): no valid trajectory within the limit
  kEstimatorLost,      // offboard/tracking -> hold (failsafe), hold -> land when lost for
                       // estimator_land_timeout_ns; ready -> idle
  kLinkLost,           // airborne -> land (failsafe); ready -> idle
  kOffboardLost,       // the autopilot left offboard (pilot took over): -> idle
  kDisarmed,           // -> idle
  kLanded,             // land -> idle (landed and disarmed)
};

std::string_view state_name(FlightState s) noexcept;
std::string_view reason_name(TransitionReason r) noexcept;

enum class GoalCommandInput : std::uint8_t { kNone, kFlyTo, kHold, kLand };

struct FlightInputs {
  // Autopilot (from the link driver).
  std::uint64_t autopilot_heartbeat_ns = 0;  // last message from the autopilot (0: never)
  bool armed = false;
  bool offboard = false;  // the autopilot is in offboard mode (following our setpoints)
  bool landed = true;
  // Estimator (odometry).
  std::uint64_t odometry_stamp_ns = 0;
  bool estimator_tracking = false;  // Odometry_.estimator_state == tracking
  // Planner.
  bool trajectory_valid = false;    // a fresh trajectory for the current goal
  std::uint64_t last_valid_trajectory_ns = 0;
  bool at_goal = false;
  // Operator.
  GoalCommandInput command = GoalCommandInput::kNone;  // new command this update (edge)
};

struct FlightLimits {
  std::int64_t link_timeout_ns = 500'000'000;
  std::int64_t estimator_timeout_ns = 200'000'000;
  std::int64_t planner_timeout_ns = 1'000'000'000;  // tracking without a valid trajectory this long: hold
  std::int64_t estimator_land_timeout_ns = 2'000'000'000;  // estimator lost this long (airborne): land
};

struct Transition {
  FlightState from = FlightState::kIdle;
  FlightState to = FlightState::kIdle;
  TransitionReason reason = TransitionReason::kNone;
  bool changed() const noexcept { return reason != TransitionReason::kNone; }
};

class FlightStateMachine {
 public:
  explicit FlightStateMachine(const FlightLimits& limits = {}) noexcept : limits_(limits) {}
  // One step: at most one transition per call.
  Transition update(const FlightInputs& in, std::uint64_t now_ns) noexcept;
  FlightState state() const noexcept { return state_; }
  std::uint64_t transitions() const noexcept { return transitions_; }
  bool goal_pending() const noexcept { return pending_goal_; }

 private:
  Transition go(FlightState to, TransitionReason why) noexcept;
  FlightLimits limits_;
  FlightState state_ = FlightState::kIdle;
  bool pending_goal_ = false;  // a fly-to command not yet backed by a valid trajectory
  std::uint64_t estimator_lost_since_ns_ = 0;  // 0: the estimator is fine
  std::uint64_t transitions_ = 0;
};

}  // namespace apace::guidance

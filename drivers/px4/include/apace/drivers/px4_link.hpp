#pragma once
// AutopilotLink to PX4 through the uXRCE-DDS agent, as a PX4 companion computer talks to it
// (PX4 v1.15 messages): TrajectorySetpoint on fmu/in/trajectory_setpoint (NED, jerk NaN),
// OffboardControlMode on fmu/in/offboard_control_mode at a fixed rate (PX4 leaves offboard
// when it comes slower than 2 Hz), vehicle_status and vehicle_odometry read from fmu/out.
// The link is "heard" through vehicle_status: its age gives connected / stale / lost.
#include <cstdint>
#include <string>

#include "apace/core/error.hpp"
#include "apace/drivers/autopilot_link.hpp"
#include "apace/drivers/px4_messages.hpp"
#include "apace/rt/dds.hpp"

namespace apace::drivers {

struct Px4LinkConfig {
  std::string topic_namespace;   // "" or e.g. "px4_1"
  std::string topic_suffix;      // "" (v1.15), "_v1", ...
  std::int64_t offboard_period_us = 100'000;  // 10 Hz
  std::int64_t stale_after_us = 1'000'000;    // vehicle_status older than this
  std::int64_t lost_after_us = 2'000'000;
  int max_samples_per_poll = 8;
};

class Px4Link final : public AutopilotLink {
 public:
  // Creates the topics, writers and readers on the participant. `now_us`: CLOCK_MONOTONIC.
  Status configure(const rt::Participant& participant, const Px4LinkConfig& config, std::int64_t now_us);

  SendResult send_setpoint(const SetpointEnu& sp, std::int64_t now_us) noexcept override;
  void poll(std::int64_t now_us) noexcept override;
  const AutopilotState& autopilot() const noexcept override { return autopilot_; }
  LinkHealth health(std::int64_t now_us) const noexcept override;

  const px4::TrajectorySetpoint& last_sent() const noexcept { return last_sent_; }
  const std::string& setpoint_topic() const noexcept { return setpoint_topic_; }

 private:
  void publish_offboard_mode(std::int64_t now_us) noexcept;
  std::uint64_t autopilot_time_us(std::int64_t local_us) const noexcept;
  void on_status(const px4::VehicleStatus& s, std::int64_t now_us) noexcept;
  void on_odometry(const px4::VehicleOdometry& o, std::int64_t now_us) noexcept;

  Px4LinkConfig config_;
  rt::Topic<px4::TrajectorySetpoint> sp_topic_;
  rt::Topic<px4::OffboardControlMode> mode_topic_;
  rt::Topic<px4::VehicleStatus> status_topic_;
  rt::Topic<px4::VehicleOdometry> odom_topic_;
  rt::Writer<px4::TrajectorySetpoint> sp_writer_;
  rt::Writer<px4::OffboardControlMode> mode_writer_;
  rt::Reader<px4::VehicleStatus> status_reader_;
  rt::Reader<px4::VehicleOdometry> odom_reader_;
  std::string setpoint_topic_;
  AutopilotState autopilot_;
  LinkCounters counters_;
  px4::TrajectorySetpoint last_sent_{};
  std::int64_t next_mode_us_ = 0;
  bool offset_valid_ = false;
  std::int64_t offset_us_ = 0;  // autopilot clock - local CLOCK_MONOTONIC (smallest seen: least delayed)
  std::int64_t offset_updated_us_ = 0;
  bool configured_ = false;
};

}  // namespace apace::drivers

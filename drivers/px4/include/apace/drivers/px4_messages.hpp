#pragma once
// PX4 v1.15's uORB messages as the uXRCE-DDS agent exposes them (drivers/px4/msg/px4_msgs.idl,
// compiled by idlc), their topic names and the QoS PX4's uxrce_dds_client uses.
#include <string>

#include "apace/rt/dds.hpp"
#include "px4_msgs.h"

namespace apace::drivers::px4 {

using TrajectorySetpoint = px4_msgs_msg_dds__TrajectorySetpoint_;
using OffboardControlMode = px4_msgs_msg_dds__OffboardControlMode_;
using VehicleOdometry = px4_msgs_msg_dds__VehicleOdometry_;
using VehicleStatus = px4_msgs_msg_dds__VehicleStatus_;

inline constexpr std::uint8_t kArmingStateArmed = 2;
inline constexpr std::uint8_t kNavStateOffboard = 14;
inline constexpr std::uint8_t kPoseFrameNed = 1;
inline constexpr std::uint8_t kVelocityFrameNed = 1;

// "rt/[NS/]fmu/DIR/NAME[SUFFIX]": PX4's uxrce_dds_client names its topics rt/fmu/in/... and
// rt/fmu/out/... (rt/NS/fmu/... with a client namespace); releases after v1.15 append a
// message version to versioned messages (e.g. fmu/in/trajectory_setpoint_v1 — hence SUFFIX).
std::string topic_name(const std::string& ns, const char* direction, const char* name, const std::string& suffix);

}  // namespace apace::drivers::px4

namespace apace::rt {
// PX4's uxrce_dds_client: its readers (fmu/in) are best effort, volatile, keep last; its
// writers (fmu/out) best effort, transient local, keep last. Ours mirror them.
#define APACE_PX4_MESSAGE APACE_DDS_MESSAGE_TRAITS
APACE_PX4_MESSAGE(drivers::px4::TrajectorySetpoint, px4_msgs_msg_dds__TrajectorySetpoint_, "rt/fmu/in/trajectory_setpoint",
                  QosProfile::kSensorData)
APACE_PX4_MESSAGE(drivers::px4::OffboardControlMode, px4_msgs_msg_dds__OffboardControlMode_,
                  "rt/fmu/in/offboard_control_mode", QosProfile::kSensorData)
APACE_PX4_MESSAGE(drivers::px4::VehicleOdometry, px4_msgs_msg_dds__VehicleOdometry_, "rt/fmu/out/vehicle_odometry",
                  QosProfile::kSensorDataLatched)
APACE_PX4_MESSAGE(drivers::px4::VehicleStatus, px4_msgs_msg_dds__VehicleStatus_, "rt/fmu/out/vehicle_status",
                  QosProfile::kSensorDataLatched)
#undef APACE_PX4_MESSAGE
}  // namespace apace::rt

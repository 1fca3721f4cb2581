# apace_msgs/AutopilotStatus: equivalent of apace_msgs::msg::dds_::AutopilotStatus_ in rt/msg/apace_msgs.idl
# (the IDL is what the build compiles; keep both in step, rt_messages_test compares them).
apace_msgs/Header header  # frame: FRAME_MAP_ENU (no spatial data)
uint8 link  # 0 none, 1 cyphal, 2 px4
uint8 link_state  # 0 waiting (never heard), 1 connected, 2 stale, 3 lost
bool bus_off  # CAN controller bus-off (cyphal)
uint64 last_heard_ns  # CLOCK_MONOTONIC of the last heartbeat / vehicle_status (0: never)
int64 heard_age_ns  # -1: never heard
bool state_known  # armed / offboard come from the autopilot (px4 vehicle_status)
bool armed
bool offboard  # the autopilot follows our setpoints (PX4 nav_state OFFBOARD)
bool failsafe
uint8 px4_arming_state  # VehicleStatus.arming_state (1 disarmed, 2 armed)
uint8 px4_nav_state  # VehicleStatus.nav_state (14 offboard)
uint64 px4_status_timestamp_us  # VehicleStatus.timestamp (autopilot clock)
uint8 cyphal_health  # uavcan.node.Heartbeat health (0 nominal .. 3 warning)
uint8 cyphal_mode  # Heartbeat mode (0 operational)
uint32 cyphal_uptime_s
bool time_offset_valid
int64 time_offset_us  # autopilot clock - local CLOCK_MONOTONIC
uint64 setpoints_sent
uint64 send_failures  # would block, bus-off, I/O error
uint64 malformed  # frames / samples rejected by the link

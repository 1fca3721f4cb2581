# apace_msgs/Setpoint: equivalent of apace_msgs::msg::dds_::Setpoint_ in rt/msg/apace_msgs.idl
# (the IDL is what the build compiles; keep both in step, rt_messages_test compares them).
apace_msgs/Header header  # frame: FRAME_MAP_ENU
uint32 plan_id  # trajectory it was sampled from (0: none)
uint8 mode  # 0 tracking, 1 holding (stale input or trajectory too far), 2 idle (no input yet), 3 rejoining (closing in on the trajectory)
float64[3] position_m
float64[3] velocity_mps
float64[3] acceleration_mps2
float64 yaw_rad
float64 yaw_rate_radps

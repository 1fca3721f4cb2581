# apace_msgs/Goal: equivalent of apace_msgs::msg::dds_::Goal_ in rt/msg/apace_msgs.idl
# (the IDL is what the build compiles; keep both in step, rt_messages_test compares them).
apace_msgs/Header header  # frame: FRAME_MAP_ENU
uint32 goal_id  # increments per new goal
uint8 command  # 0 fly to position_m, 1 hold, 2 land
float64[3] position_m
bool has_yaw
float64 yaw_rad  # used when has_yaw

# apace_msgs/Trajectory: equivalent of apace_msgs::msg::dds_::Trajectory_ in rt/msg/apace_msgs.idl
# (the IDL is what the build compiles; keep both in step, rt_messages_test compares them).
apace_msgs/Header header  # frame: FRAME_MAP_ENU
uint32 plan_id
uint32 goal_id
uint64 start_time_ns  # CLOCK_MONOTONIC at t = 0
float64 knot_span_s
uint32 num_position_points  # <= MAX_CONTROL_POINTS
float64[480] position_m  # x0 y0 z0 x1 ... (3 * MAX_CONTROL_POINTS)
uint32 num_yaw_points  # <= MAX_CONTROL_POINTS
float64[160] yaw_rad

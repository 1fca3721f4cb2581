# apace_msgs/PlannerStatus: equivalent of apace_msgs::msg::dds_::PlannerStatus_ in rt/msg/apace_msgs.idl
# (the IDL is what the build compiles; keep both in step, rt_messages_test compares them).
apace_msgs/Header header
uint32 plan_id  # last successful plan (0: none yet)
uint32 goal_id
uint8 last_status  # apace::ErrorCode of the last attempt (0 ok)
float64 planning_time_s  # last attempt
float64 length_m  # of the trajectory in use
float64 duration_s
float64 min_clearance_m
float64 max_speed_mps
uint64 plans  # attempts
uint64 failures
uint64 deadline_misses

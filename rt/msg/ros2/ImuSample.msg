# apace_msgs/ImuSample: equivalent of apace_msgs::msg::dds_::ImuSample_ in rt/msg/apace_msgs.idl
# (the IDL is what the build compiles; keep both in step, rt_messages_test compares them).
uint64 stamp_ns  # CLOCK_MONOTONIC of the sample
float64[3] angular_velocity_radps  # body FLU
float64[3] linear_acceleration_mps2  # specific force, body FLU (level and still: +9.81 on z)

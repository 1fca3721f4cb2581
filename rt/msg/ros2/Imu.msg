# apace_msgs/Imu: equivalent of apace_msgs::msg::dds_::Imu_ in rt/msg/apace_msgs.idl
# (the IDL is what the build compiles; keep both in step, rt_messages_test compares them).
apace_msgs/Header header  # frame: FRAME_BODY_FLU; stamp_ns: the newest sample's
uint32 count  # valid entries of samples
apace_msgs/ImuSample[32] samples  # MAX_IMU_SAMPLES

# apace_msgs/Landmarks: equivalent of apace_msgs::msg::dds_::Landmarks_ in rt/msg/apace_msgs.idl
# (the IDL is what the build compiles; keep both in step, rt_messages_test compares them).
apace_msgs/Header header  # frame: FRAME_MAP_ENU; stamp_ns: the keyframe's image
uint32 reset_counter  # Odometry.reset_counter of the estimate they belong to
uint32 snapshot  # increments per published set
uint16 batch  # 0-based index in the set
uint16 batches  # batches in the set
uint32 count  # valid entries of landmarks
apace_msgs/Landmark[256] landmarks  # MAX_LANDMARKS

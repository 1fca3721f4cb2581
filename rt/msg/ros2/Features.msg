# apace_msgs/Features: equivalent of apace_msgs::msg::dds_::Features_ in rt/msg/apace_msgs.idl
# (the IDL is what the build compiles; keep both in step, rt_messages_test compares them).
apace_msgs/Header header  # frame: FRAME_CAMERA_LEFT
uint64 image_stamp_ns
uint32 count  # valid entries of features
apace_msgs/Feature[256] features  # MAX_FEATURES

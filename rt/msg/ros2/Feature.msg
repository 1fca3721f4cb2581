# apace_msgs/Feature: equivalent of apace_msgs::msg::dds_::Feature_ in rt/msg/apace_msgs.idl
# (the IDL is what the build compiles; keep both in step, rt_messages_test compares them).
uint32 id
float32 u_px  # left image
float32 v_px
float32 disparity_px  # < 0: not matched in the right image

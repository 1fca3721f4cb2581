# apace_msgs/CameraFrames: equivalent of apace_msgs::msg::dds_::CameraFrames_ in rt/msg/apace_msgs.idl
# (the IDL is what the build compiles; keep both in step, rt_messages_test compares them).
apace_msgs/Header header  # frame: FRAME_CAMERA_LEFT
uint32 width_px
uint32 height_px
uint64 exposure_ns
uint8[307200] left  # IMAGE_WIDTH_PX * IMAGE_HEIGHT_PX
uint8[307200] right

# apace_msgs/Header: equivalent of apace_msgs::msg::dds_::Header_ in rt/msg/apace_msgs.idl
# (the IDL is what the build compiles; keep both in step, rt_messages_test compares them).
# Message-set constants (IDL module apace_msgs::msg).
uint16 MSG_VERSION=2
uint32 IMAGE_WIDTH_PX=640
uint32 IMAGE_HEIGHT_PX=480
uint32 MAX_FEATURES=256
uint32 MAX_LANDMARKS=256
uint32 MAX_CONTROL_POINTS=160
uint32 HISTOGRAM_BUCKETS=24
uint8 FRAME_MAP_ENU=0
uint8 FRAME_BODY_FLU=1
uint8 FRAME_CAMERA_LEFT=2
uint32 CLOCK_TOPICS=8
uint8 CLOCK_TOPIC_CAMERA_FRAMES=0
uint8 CLOCK_TOPIC_ODOMETRY=1
uint8 CLOCK_TOPIC_GOAL=2
uint8 CLOCK_TOPIC_TRAJECTORY=3
uint8 CLOCK_TOPIC_SETPOINT=4
uint8 CLOCK_TOPIC_AUTOPILOT_STATUS=5
uint8 CLOCK_COMMAND_STEP=0
uint8 CLOCK_COMMAND_END=1
uint16 version  # MSG_VERSION
uint8 frame  # FRAME_*
uint64 seq  # per writer, starts at 1
uint64 stamp_ns  # CLOCK_MONOTONIC of the data (not of the write)

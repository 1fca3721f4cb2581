# apace_msgs/Landmark: equivalent of apace_msgs::msg::dds_::Landmark_ in rt/msg/apace_msgs.idl
# (the IDL is what the build compiles; keep both in step, rt_messages_test compares them).
float64[3] position_m  # FRAME_MAP_ENU
uint32 id  # the Feature.id of its track; never reused
float32 depth_sigma_m  # 1-sigma along the ray from its stereo triangulation (0.5 px disparity)
float32 reprojection_px  # RMS reprojection error over its observations
uint16 observations  # frames it was tracked in, its triangulation included

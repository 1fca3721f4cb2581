# apace_msgs/Odometry: equivalent of apace_msgs::msg::dds_::Odometry_ in rt/msg/apace_msgs.idl
# (the IDL is what the build compiles; keep both in step, rt_messages_test compares them).
apace_msgs/Header header  # frame: FRAME_MAP_ENU
float64[3] position_m
float64[4] orientation_xyzw  # body FLU to map ENU, unit quaternion
float64[3] velocity_mps  # map ENU
float64[3] angular_velocity_radps  # body FLU
float64[36] pose_covariance  # row-major 6x6 over (x y z, rotations about the map x y z axes), m^2 / rad^2; estimated by the VO
float64[9] velocity_covariance  # row-major 3x3, (m/s)^2
uint8 estimator_state  # 0 initializing, 1 tracking, 2 degraded, 3 lost
uint8 source  # 0 simulated (ground truth + noise), 1 visual odometry, 2 ground truth (apace-sim)
uint32 reset_counter  # increments at every (re-)initialization or discontinuous correction of the estimate

# apace_msgs/FlightState: equivalent of apace_msgs::msg::dds_::FlightState_ in rt/msg/apace_msgs.idl
# (the IDL is what the build compiles; keep both in step, rt_messages_test compares them).
apace_msgs/Header header  # frame: FRAME_MAP_ENU
uint8 state  # 0 idle, 1 ready, 2 offboard, 3 tracking, 4 hold, 5 land
uint8 previous_state  # before the last transition
uint8 reason  # of the last transition (TransitionReason)
bool link_configured  # false: no autopilot link input, the autopilot is assumed connected
uint32 goal_id  # latest goal command received
uint64 transitions  # since start
uint64 last_transition_ns  # CLOCK_MONOTONIC (0: none yet)

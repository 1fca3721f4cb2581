# apace_msgs/ClockAck: equivalent of apace_msgs::msg::dds_::ClockAck_ in rt/msg/apace_msgs.idl
# (the IDL is what the build compiles; keep both in step, rt_messages_test compares them).
# A process's answer to Clock once its loop bodies for that step ran.
apace_msgs/Header header  # stamp_ns = the step's now_ns
uint64 step
uint8[16] process  # NUL-terminated
uint64 iterations  # loop bodies run in this step
uint64 next_due_ns  # simulated time of its next loop body (no Clock needed before)
uint64[8] published_seq  # last header.seq written per CLOCK_TOPIC_* (0: none)

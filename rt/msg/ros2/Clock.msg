# apace_msgs/Clock: equivalent of apace_msgs::msg::dds_::Clock_ in rt/msg/apace_msgs.idl
# (the IDL is what the build compiles; keep both in step, rt_messages_test compares them).
# Lock-step runs: the conductor's simulated time for one process and the input sequence
# numbers it must have seen first. process: NUL-terminated name, IDL char[16].
apace_msgs/Header header  # stamp_ns = now_ns
uint64 step  # 1, 2, ... (per process: one Clock per step)
uint64 now_ns  # simulated time (replaces CLOCK_MONOTONIC in the process)
uint8[16] process  # addressed process, NUL-terminated
uint8 command  # CLOCK_COMMAND_STEP, CLOCK_COMMAND_END (exit 0)
uint64[8] required_seq  # CLOCK_TOPICS, by CLOCK_TOPIC_* (0: nothing required)

# apace_msgs/LoopStatus: equivalent of apace_msgs::msg::dds_::LoopStatus_ in rt/msg/apace_msgs.idl
# (the IDL is what the build compiles; keep both in step, rt_messages_test compares them).
# process and loop: NUL-terminated names, IDL char[16] (same CDR bytes as uint8[16]).
apace_msgs/Header header
uint8[16] process  # NUL-terminated
uint8[16] loop
uint64 period_ns
uint64 iterations
uint64 overruns  # work longer than the period
uint64 dropped_messages  # wrong version / non-finite, since start
uint64 loaned_writes  # samples written through a shared-memory loan
uint64 copied_writes  # samples copied (no loan available: UDP)
uint64 max_lateness_ns
uint64 max_work_ns
uint64[24] lateness_hist  # HISTOGRAM_BUCKETS, bucket edges in rt/README.md
uint64[24] work_hist

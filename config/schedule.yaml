# The one schedule table: every real-time thread of every process, applied at start
# (apply_schedule in rt/). SCHED_FIFO priority 1..98 (0: SCHED_OTHER), cpu -1: any.
# When the kernel refuses a setting (no CAP_SYS_NICE / RLIMIT_MEMLOCK), the process logs
# which one once and runs on. period_s documents the loop's rate (the process config sets it).
version: 1
lock_memory: true          # mlockall(MCL_CURRENT | MCL_FUTURE)
prefault_stack_kib: 256    # stack touched at start
threads:
  - {process: apace-setpoint, thread: loop, period_s: 0.01, priority: 80, cpu: 1}
  - {process: apace-vio,      thread: loop, period_s: 0.01, priority: 70, cpu: 1}
  # The estimator's back end (the runner's worker thread): not real-time, off the loops' core.
  - {process: apace-vio,      thread: back_end, period_s: 0.0, priority: 0, cpu: 0}
  - {process: apace-planner,  thread: plan, period_s: 0.02, priority: 50, cpu: 0}
  # The simulator (HIL only) is the world, not flight software: no real-time priority.
  - {process: apace-sim,      thread: loop, period_s: 0.05, priority: 0, cpu: -1}
  # The recorder writes files: not real-time either.
  - {process: apace-record,   thread: loop, period_s: 0.05, priority: 0, cpu: -1}

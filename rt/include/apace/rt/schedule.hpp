#pragma once
// The one schedule table (config/schedule.yaml): process, thread, period, SCHED_FIFO
// priority, CPU. apply_schedule() sets what it can (mlockall, stack pre-faulting, affinity,
// SCHED_FIFO) and reports each setting the kernel refused; the process logs that once and
// runs on (a development machine usually lacks CAP_SYS_NICE).
#include <cstdint>
#include <string>
#include <vector>

#include "apace/core/error.hpp"

namespace apace::rt {

struct ThreadSchedule {
  std::string process;       // e.g. "apace-setpoint"
  std::string thread;        // e.g. "loop"
  double period_s = 0.0;     // 0: event driven
  int priority = 0;          // SCHED_FIFO 1..98; 0: SCHED_OTHER
  int cpu = -1;              // -1: any
};

struct Schedule {
  bool lock_memory = true;          // mlockall(MCL_CURRENT | MCL_FUTURE)
  int prefault_stack_kib = 256;     // touched at start so the loop never page-faults on its stack
  std::vector<ThreadSchedule> threads;
  const ThreadSchedule* find(const std::string& process, const std::string& thread) const noexcept;
};

Result<Schedule> parse_schedule(const std::string& text, const std::string& source_name);
Result<Schedule> load_schedule(const std::string& path);

// What apply_schedule did: one line per refused setting ("SCHED_FIFO priority 80: Operation
// not permitted"); empty when everything was applied.
struct ScheduleReport {
  std::vector<std::string> refused;
  std::vector<std::string> applied;
};
// Applies to the calling thread (and mlockall to the process).
ScheduleReport apply_schedule(const Schedule& schedule, const ThreadSchedule& thread);

}  // namespace apace::rt

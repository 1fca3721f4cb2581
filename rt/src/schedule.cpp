#include "apace/rt/schedule.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstring>

#include "apace/core/yaml_reader.hpp"
#include "apace/rt/syscall.hpp"

namespace apace::rt {

const ThreadSchedule* Schedule::find(const std::string& process, const std::string& thread) const noexcept {
  for (const auto& t : threads)
    if (t.process == process && t.thread == thread) return &t;
  return nullptr;
}

namespace {
Result<Schedule> read(YamlDoc doc) {
  Schedule s;
  const YamlNode root = doc.root();
  root.required("version").integer(1, 1);
  if (auto n = root.optional("lock_memory")) s.lock_memory = n->boolean();
  s.prefault_stack_kib = static_cast<int>(root.number_or("prefault_stack_kib", s.prefault_stack_kib, 0, 8192));
  const YamlNode threads = root.required("threads");
  if (threads.ok() && !threads.is_sequence()) threads.fail("must be a list");
  for (std::size_t i = 0; threads.ok() && i < threads.size(); ++i) {
    const YamlNode t = threads.at(i);
    ThreadSchedule ts;
    ts.process = t.required("process").string();
    ts.thread = t.required("thread").string();
    ts.period_s = t.number_or("period_s", 0.0, 0.0, 10.0);
    ts.priority = static_cast<int>(t.required("priority").integer(0, 98));
    ts.cpu = static_cast<int>(t.required("cpu").integer(-1, 1023));
    t.finish();
    if (doc.ok()) {
      for (const auto& other : s.threads)
        if (other.process == ts.process && other.thread == ts.thread)
          t.fail("duplicate entry for " + ts.process + "/" + ts.thread);
    }
    s.threads.push_back(ts);
  }
  root.finish();
  if (!doc.ok()) return Unexpected<Error>{doc.error()};
  return s;
}

// Touches `kib` KiB of stack so later growth does not page-fault (with mlockall they stay).
__attribute__((noinline)) void prefault_stack(int kib) {
  if (kib <= 0) return;
  constexpr std::size_t kChunk = 4096;
  volatile char page[kChunk];
  std::memset(const_cast<char*>(page), 0, kChunk);
  prefault_stack(kib - 4);
}
}  // namespace

Result<Schedule> parse_schedule(const std::string& text, const std::string& source_name) {
  return read(YamlDoc::from_string(text, source_name));
}
Result<Schedule> load_schedule(const std::string& path) { return read(YamlDoc::from_file(path)); }

ScheduleReport apply_schedule(const Schedule& schedule, const ThreadSchedule& thread) {
  ScheduleReport r;
  if (schedule.lock_memory) {
    if (auto s = sys_call("mlockall", [] { return mlockall(MCL_CURRENT | MCL_FUTURE); }); !s)
      r.refused.push_back("mlockall: " + s.error().text());
    else
      r.applied.push_back("mlockall");
  }
  prefault_stack(schedule.prefault_stack_kib);
  if (schedule.prefault_stack_kib > 0) r.applied.push_back("stack prefault " + std::to_string(schedule.prefault_stack_kib) + " KiB");
  if (thread.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<unsigned>(thread.cpu), &set);
    auto s = sys_call_rc("pthread_setaffinity_np", [&] { return pthread_setaffinity_np(pthread_self(), sizeof set, &set); });
    if (!s)
      r.refused.push_back("CPU affinity " + std::to_string(thread.cpu) + ": " + s.error().text());
    else
      r.applied.push_back("cpu " + std::to_string(thread.cpu));
  }
  if (thread.priority > 0) {
    sched_param sp{};
    sp.sched_priority = thread.priority;
    auto s = sys_call_rc("pthread_setschedparam", [&] { return pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp); });
    if (!s)
      r.refused.push_back("SCHED_FIFO priority " + std::to_string(thread.priority) + ": " + s.error().text());
    else
      r.applied.push_back("SCHED_FIFO " + std::to_string(thread.priority));
  } else if (sched_getscheduler(0) != SCHED_OTHER) {
    // Priority 0 is SCHED_OTHER even for a thread that inherited a real-time class.
    sched_param sp{};
    auto s = sys_call_rc("pthread_setschedparam", [&] { return pthread_setschedparam(pthread_self(), SCHED_OTHER, &sp); });
    if (!s)
      r.refused.push_back("SCHED_OTHER: " + s.error().text());
    else
      r.applied.push_back("SCHED_OTHER");
  }
  return r;
}

}  // namespace apace::rt

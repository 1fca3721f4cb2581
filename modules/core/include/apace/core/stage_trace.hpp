#pragma once
// Plan and stage boundary tracing. Planners report the start and end of each plan and stage
// through one process-wide hook; without one (the default) a report costs an atomic load
// and a branch. Processes built with APACE_LTTNG install the LTTng-UST provider
// (rt/tracing); tests install a recorder. A hook must not allocate, block or throw: it runs
// on the planning path. The strings are valid for the call only (LTTng copies them).
#include <atomic>

namespace apace {

enum class TraceEvent : int { kPlanBegin = 0, kPlanEnd = 1, kStageBegin = 2, kStageEnd = 3 };

// name: the planner ("apace", "pag", "paw") for plan events, the stage ("frontend",
// "position", "yaw_search", "yaw") for stage events. count: the stage's iterations at its end,
// 0 otherwise. outcome: at the end, what ended the stage or the plan's status name; else "".
using TraceHook = void (*)(TraceEvent event, const char* name, int count, const char* outcome) noexcept;

namespace detail {
inline std::atomic<TraceHook> g_trace_hook{nullptr};
}

// Installs (or with nullptr removes) the process's hook; returns the previous one.
inline TraceHook set_trace_hook(TraceHook hook) noexcept {
  return detail::g_trace_hook.exchange(hook, std::memory_order_acq_rel);
}

inline void trace(TraceEvent event, const char* name, int count = 0, const char* outcome = "") noexcept {
  if (const TraceHook hook = detail::g_trace_hook.load(std::memory_order_acquire)) hook(event, name, count, outcome);
}

}  // namespace apace

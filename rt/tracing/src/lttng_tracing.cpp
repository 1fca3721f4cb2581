#include "apace/rt/tracing.hpp"

#include "apace/core/stage_trace.hpp"

#if APACE_WITH_LTTNG
#define LTTNG_UST_TRACEPOINT_CREATE_PROBES
#define LTTNG_UST_TRACEPOINT_DEFINE
#include "apace_tp.h"
#endif

namespace apace {

#if APACE_WITH_LTTNG
namespace {
void lttng_hook(TraceEvent event, const char* name, int count, const char* outcome) noexcept {
  switch (event) {
    case TraceEvent::kPlanBegin: lttng_ust_tracepoint(apace, plan_begin, name); break;
    case TraceEvent::kPlanEnd: lttng_ust_tracepoint(apace, plan_end, name, outcome); break;
    case TraceEvent::kStageBegin: lttng_ust_tracepoint(apace, stage_begin, name); break;
    case TraceEvent::kStageEnd: lttng_ust_tracepoint(apace, stage_end, name, count, outcome); break;
  }
}
}  // namespace

bool tracing_compiled_in() noexcept { return true; }
bool install_lttng_tracing() noexcept {
  set_trace_hook(&lttng_hook);
  return true;
}
#else
bool tracing_compiled_in() noexcept { return false; }
bool install_lttng_tracing() noexcept { return false; }
#endif

}  // namespace apace

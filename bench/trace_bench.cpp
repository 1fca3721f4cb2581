// Cost of a plan/stage trace point: with no hook, and with the LTTng-UST hook installed but
// no tracing session (the normal flight configuration). Part of apace-bench.
#include <benchmark/benchmark.h>

#include "apace/core/stage_trace.hpp"
#include "apace/rt/tracing.hpp"

namespace {

using namespace apace;

void BM_TracePointNoHook(benchmark::State& state) {
  const TraceHook previous = set_trace_hook(nullptr);
  for (auto _ : state) trace(TraceEvent::kStageEnd, "position", 150, "max_iterations");
  set_trace_hook(previous);
}
BENCHMARK(BM_TracePointNoHook);

void BM_TracePointLttngNoSession(benchmark::State& state) {
  if (!install_lttng_tracing()) {
    state.SkipWithError("built without LTTng-UST");
    return;
  }
  for (auto _ : state) trace(TraceEvent::kStageEnd, "position", 150, "max_iterations");
  set_trace_hook(nullptr);
}
BENCHMARK(BM_TracePointLttngNoSession);

}  // namespace

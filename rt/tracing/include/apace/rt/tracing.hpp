#pragma once
// LTTng-UST tracing of plan and stage boundaries (provider "apace", events plan_begin,
// plan_end, stage_begin, stage_end). Built in when CMake finds liblttng-ust (APACE_LTTNG=AUTO,
// the default) or with APACE_LTTNG=ON; with APACE_LTTNG=OFF these report false and the
// planners' trace points stay a null hook. Commands to capture a trace: rt/README.md.
namespace apace {

// True when this build has the LTTng-UST provider.
bool tracing_compiled_in() noexcept;
// Routes the planners' trace points to LTTng (call once at start-up); false without LTTng.
// With no tracing session enabled, a trace point costs ~2 ns (apace-bench, TracePoint).
bool install_lttng_tracing() noexcept;

}  // namespace apace

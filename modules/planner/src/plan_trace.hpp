#pragma once
// The planners' side of apace/core/stage_trace.hpp: stage ends recorded with their summary,
// and a scope that traces a plan's begin and end.
#include "apace/core/stage_trace.hpp"
#include "apace/planner/planner.hpp"

namespace apace {

// Appends a finished stage to the summary and traces its end.
inline void record_stage(PlanSummary& summary, const StageSummary& stage) {
  trace(TraceEvent::kStageEnd, stage.name.c_str(), stage.iterations, stage.ended_by.c_str());
  summary.stages.push_back(stage);
}

// Traces a plan's begin now and its end (with the summary's status) when it goes out of scope.
class PlanTrace {
 public:
  PlanTrace(const char* planner, const PlanSummary& summary) noexcept : planner_(planner), summary_(summary) {
    trace(TraceEvent::kPlanBegin, planner_);
  }
  ~PlanTrace() { trace(TraceEvent::kPlanEnd, planner_, 0, error_name(summary_.status).data()); }
  PlanTrace(const PlanTrace&) = delete;
  PlanTrace& operator=(const PlanTrace&) = delete;

 private:
  const char* planner_;
  const PlanSummary& summary_;
};

}  // namespace apace

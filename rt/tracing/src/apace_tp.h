// LTTng-UST tracepoint provider "apace": plan and stage boundaries (see
// apace/core/stage_trace.hpp). Read with: lttng enable-event -u 'apace:*'.
#undef LTTNG_UST_TRACEPOINT_PROVIDER
#define LTTNG_UST_TRACEPOINT_PROVIDER apace

#undef LTTNG_UST_TRACEPOINT_INCLUDE
#define LTTNG_UST_TRACEPOINT_INCLUDE "apace_tp.h"

#if !defined(APACE_TP_H) || defined(LTTNG_UST_TRACEPOINT_HEADER_MULTI_READ)
#define APACE_TP_H

#include <lttng/tracepoint.h>

LTTNG_UST_TRACEPOINT_EVENT(apace, plan_begin, LTTNG_UST_TP_ARGS(const char*, planner),
                           LTTNG_UST_TP_FIELDS(lttng_ust_field_string(planner, planner)))

LTTNG_UST_TRACEPOINT_EVENT(apace, plan_end, LTTNG_UST_TP_ARGS(const char*, planner, const char*, status),
                           LTTNG_UST_TP_FIELDS(lttng_ust_field_string(planner, planner)
                                                   lttng_ust_field_string(status, status)))

LTTNG_UST_TRACEPOINT_EVENT(apace, stage_begin, LTTNG_UST_TP_ARGS(const char*, stage),
                           LTTNG_UST_TP_FIELDS(lttng_ust_field_string(stage, stage)))

LTTNG_UST_TRACEPOINT_EVENT(apace, stage_end, LTTNG_UST_TP_ARGS(const char*, stage, int, iterations, const char*, ended_by),
                           LTTNG_UST_TP_FIELDS(lttng_ust_field_string(stage, stage)
                                                   lttng_ust_field_integer(int, iterations, iterations)
                                                       lttng_ust_field_string(ended_by, ended_by)))

#endif  // APACE_TP_H

#include <lttng/tracepoint-event.h>

# One GoogleTest executable per subject, named after it (tests/bspline_test.cpp tests
# modules/bspline). Labels: unit (all), timing (deadline/rate checks, skipped under
# sanitizers), integration (starts processes), hil.
# Allocation counter (replaces global operator new) and gradient-check helpers.
add_library(apace_test_support STATIC support/alloc_counter.cpp)
target_include_directories(apace_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

macro(apace_test_if target)
  if(TARGET ${target})
    apace_test(${ARGN})
  endif()
endmacro()

apace_test_if(apace_core core_test SOURCES core_test.cpp DEPS apace::core)
apace_test_if(apace_core core_yaml_test SOURCES core_yaml_test.cpp DEPS apace::core)
apace_test_if(apace_bspline bspline_test SOURCES bspline_test.cpp DEPS apace::bspline)
apace_test_if(apace_map map_test SOURCES map_test.cpp DEPS apace::map)
apace_test_if(apace_frontend frontend_test SOURCES frontend_test.cpp DEPS apace::frontend)
apace_test_if(apace_scenario scenario_test SOURCES scenario_test.cpp DEPS apace::scenario)
apace_test_if(apace_position_opt position_opt_test SOURCES position_opt_test.cpp DEPS apace::position_opt apace_test_support)
apace_test_if(apace_features features_test SOURCES features_test.cpp DEPS apace::features apace_test_support)
apace_test_if(apace_visibility visibility_test SOURCES visibility_test.cpp DEPS apace::visibility apace_test_support)
apace_test_if(apace_perception_cost perception_cost_test SOURCES perception_cost_test.cpp DEPS apace::perception_cost apace_test_support)
apace_test_if(apace_yaw yaw_search_test SOURCES yaw_search_test.cpp DEPS apace::yaw apace_test_support)
apace_test_if(apace_yaw paw_yaw_test SOURCES paw_yaw_test.cpp DEPS apace::yaw apace_test_support)
apace_test_if(apace_planner planner_test SOURCES planner_test.cpp DEPS apace::planner apace::scenario)
if(TARGET apace-plan)
  apace_test(apace_plan_test SOURCES apace_plan_test.cpp DEPS apace::planner LABELS integration)
  add_dependencies(apace_plan_test apace-plan)
endif()
apace_test_if(apace_planner apace_planner_test SOURCES apace_planner_test.cpp DEPS apace::planner apace::scenario)
if(NOT APACE_SANITIZER)
  apace_test_if(apace_planner apace_planner_timing_test SOURCES apace_planner_timing_test.cpp
    DEPS apace::planner apace::scenario LABELS timing)
endif()

# Real-time runtime (rt/).
apace_test_if(apace_rt rt_messages_test SOURCES rt_messages_test.cpp DEPS apace::rt)
apace_test_if(apace_rt_processes rt_runtime_test SOURCES rt_runtime_test.cpp DEPS apace::rt_processes)
apace_test_if(apace_rt rt_dds_test SOURCES rt_dds_test.cpp DEPS apace::rt TIMEOUT 60)
apace_test_if(apace_rt_processes rt_setpoint_test SOURCES rt_setpoint_test.cpp DEPS apace::rt_processes)
apace_test_if(apace_rt rt_alloc_test SOURCES rt_alloc_test.cpp DEPS apace::rt apace_test_support TIMEOUT 60)
if(NOT APACE_SANITIZER)
  apace_test_if(apace_rt rt_loop_timing_test SOURCES rt_loop_timing_test.cpp DEPS apace::rt LABELS timing TIMEOUT 60)
endif()

add_library(apace_app STATIC src/json_writer.cpp src/cli.cpp)
add_library(apace::app ALIAS apace_app)
target_include_directories(apace_app PUBLIC include)
target_compile_definitions(apace_app PRIVATE APACE_VERSION="${PROJECT_VERSION}")
apace_warnings(apace_app)

# Plan outputs (summary JSON, CSV, plots) need the planner.
if(TARGET apace_planner)
  add_library(apace_plan_report STATIC src/plan_report.cpp src/planning_inputs.cpp)
  add_library(apace::plan_report ALIAS apace_plan_report)
  target_include_directories(apace_plan_report PUBLIC include)
  target_link_libraries(apace_plan_report PUBLIC apace_app apace::planner apace::scenario apace::validation)
  target_compile_definitions(apace_plan_report PRIVATE APACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  apace_warnings(apace_plan_report)

  # apace-profile's measurements and baseline comparison.
  add_library(apace_profile STATIC src/profile.cpp)
  add_library(apace::profile ALIAS apace_profile)
  target_include_directories(apace_profile PUBLIC include)
  target_link_libraries(apace_profile PUBLIC apace_app apace::planner PRIVATE yaml-cpp)
  apace_warnings(apace_profile)

  # The world suite (apace-suite): generated worlds, every planner, exact-geometry validity.
  add_library(apace_world_suite STATIC src/world_suite_run.cpp src/world_suite_report.cpp
    src/world_suite_tables.cpp)
  add_library(apace::world_suite ALIAS apace_world_suite)
  target_include_directories(apace_world_suite PUBLIC include)
  target_link_libraries(apace_world_suite PUBLIC apace_profile apace::worlds apace::validation apace::planner
                        PRIVATE Threads::Threads)
  apace_warnings(apace_world_suite)

  # apace-profile --log: the planning requests of an MCAP log (hil/ reader + CDR decoding).
  if(TARGET apace_hil_log)
    add_library(apace_profile_log STATIC src/log_requests.cpp)
    add_library(apace::profile_log ALIAS apace_profile_log)
    target_include_directories(apace_profile_log PUBLIC include)
    target_link_libraries(apace_profile_log PUBLIC apace::planner PRIVATE apace::hil_log)
    apace_warnings(apace_profile_log)
  endif()
endif()

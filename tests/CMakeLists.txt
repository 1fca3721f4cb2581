# One GoogleTest executable per subject, named after it (tests/bspline_test.cpp tests
# modules/bspline). Labels: unit (all), timing (deadline/rate checks, skipped under
# sanitizers), integration (starts processes), hil.
# The allocation counter and guard (replace operator new and, outside sanitizers, malloc) and
# gradient-check helpers.
add_library(apace_test_support STATIC support/alloc_counter.cpp)
target_include_directories(apace_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(apace_test_support PUBLIC Eigen3::Eigen)

macro(apace_test_if target)
  if(TARGET ${target})
    apace_test(${ARGN})
  endif()
endmacro()

apace_test(alloc_guard_test SOURCES alloc_guard_test.cpp DEPS apace_test_support Eigen3::Eigen)
set_target_properties(alloc_guard_test PROPERTIES ENABLE_EXPORTS ON)  # named frames in the guard's stack
apace_test_if(apace_core core_test SOURCES core_test.cpp DEPS apace::core)
apace_test_if(apace_core core_yaml_test SOURCES core_yaml_test.cpp DEPS apace::core)
apace_test_if(apace_bspline bspline_test SOURCES bspline_test.cpp DEPS apace::bspline apace_test_support)
apace_test_if(apace_optim optim_test SOURCES optim_test.cpp DEPS apace::optim)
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
# modules/guidance: the flight logic, DDS-free, so the target build (qemu) runs it too.
apace_test_if(apace_guidance guidance_setpoint_test SOURCES guidance_setpoint_test.cpp DEPS apace::guidance apace_test_support)
apace_test_if(apace_guidance guidance_braking_stop_test SOURCES guidance_braking_stop_test.cpp DEPS apace::guidance)
apace_test_if(apace_guidance guidance_flight_state_test SOURCES guidance_flight_state_test.cpp DEPS apace::guidance)
apace_test_if(apace_guidance guidance_plan_decision_test SOURCES guidance_plan_decision_test.cpp DEPS apace::guidance)
apace_test_if(apace_planner plan_trace_test SOURCES plan_trace_test.cpp DEPS apace::planner apace::scenario)
apace_test_if(apace_planner yaw_covisibility_test SOURCES yaw_covisibility_test.cpp DEPS apace::planner apace_test_support)
apace_test_if(apace_planner perception_bounds_test SOURCES perception_bounds_test.cpp DEPS apace::planner apace_test_support)
if(TARGET apace-plan)
  apace_test(apace_plan_test SOURCES apace_plan_test.cpp DEPS apace::planner LABELS integration)
  add_dependencies(apace_plan_test apace-plan)
  apace_test(profile_test SOURCES profile_test.cpp DEPS apace::profile)
  apace_test(apace_profile_test SOURCES apace_profile_test.cpp DEPS apace::planner LABELS integration)
  add_dependencies(apace_profile_test apace-profile)
  if(TARGET apace_profile_log)
    apace_test(profile_log_test SOURCES profile_log_test.cpp
      DEPS apace::profile_log apace::profile apace::plan_report apace::hil_log)
    add_dependencies(profile_log_test apace-profile)
  endif()
  if(APACE_WITH_LTTNG)
    apace_test(lttng_trace_test SOURCES lttng_trace_test.cpp DEPS apace::planner LABELS integration)
    add_dependencies(lttng_trace_test apace-plan)
  endif()
endif()
apace_test_if(apace_validation exact_geometry_test SOURCES exact_geometry_test.cpp DEPS apace::validation apace::planner)
apace_test_if(apace_worlds worlds_test SOURCES worlds_test.cpp DEPS apace::worlds apace::scenario)
# Never an ok plan that is invalid on the exact geometry, over 200 random worlds (20 under
# sanitizers and qemu); label property.
apace_test_if(apace_worlds clearance_repair_test SOURCES clearance_repair_test.cpp
  DEPS apace::worlds apace::validation apace::planner apace_test_support)
apace_test_if(apace_worlds world_property_test SOURCES world_property_test.cpp
  DEPS apace::worlds apace::validation apace::planner LABELS property TIMEOUT 600)
if(TARGET apace_world_suite)
  apace_test(world_suite_test SOURCES world_suite_test.cpp DEPS apace::world_suite)
endif()
apace_test_if(apace_planner apace_planner_test SOURCES apace_planner_test.cpp DEPS apace::planner apace::scenario)
if(NOT APACE_SANITIZER)
  apace_test_if(apace_planner apace_planner_timing_test SOURCES apace_planner_timing_test.cpp
    DEPS apace::planner apace::scenario LABELS timing)
endif()
apace_test_if(apace_hil renderer_test SOURCES renderer_test.cpp DEPS apace::hil)
apace_test_if(apace_hil vio_test SOURCES vio_test.cpp DEPS apace::hil apace::vio)
apace_test_if(apace_hil vio_gyro_test SOURCES vio_gyro_test.cpp DEPS apace::hil apace::vio)
apace_test_if(apace_hil vio_allocation_test SOURCES vio_allocation_test.cpp DEPS apace::hil apace::vio apace_test_support)
apace_test_if(apace_hil relative_pose_error_test SOURCES relative_pose_error_test.cpp DEPS apace::hil)
apace_test_if(apace_vio stereo_rectification_test SOURCES stereo_rectification_test.cpp DEPS apace::vio apace_test_support)
apace_test_if(apace_vio motion_prior_test SOURCES motion_prior_test.cpp DEPS apace::vio)
apace_test_if(apace_vio pose_covariance_test SOURCES pose_covariance_test.cpp DEPS apace::vio)
apace_test_if(apace_vio sliding_window_ba_test SOURCES sliding_window_ba_test.cpp DEPS apace::vio)
apace_test_if(apace_vio marginalization_test SOURCES marginalization_test.cpp DEPS apace::vio)
apace_test_if(apace_vio async_back_end_test SOURCES async_back_end_test.cpp DEPS apace::vio)
apace_test_if(apace_vio imu_preintegration_test SOURCES imu_preintegration_test.cpp DEPS apace::vio apace_test_support)
apace_test_if(apace_vio imu_factor_test SOURCES imu_factor_test.cpp DEPS apace::vio)
apace_test_if(apace_vio visual_inertial_window_test SOURCES visual_inertial_window_test.cpp DEPS apace::vio)
apace_test_if(apace_vio gyro_integrator_test SOURCES gyro_integrator_test.cpp DEPS apace::vio)
apace_test_if(apace_hil imu_sim_test SOURCES imu_sim_test.cpp DEPS apace::hil)
apace_test_if(apace_hil evaluation_test SOURCES evaluation_test.cpp DEPS apace::hil apace::planner)
if(TARGET apace-eval)
  apace_test(apace_eval_test SOURCES apace_eval_test.cpp LABELS integration)
  add_dependencies(apace_eval_test apace-eval)
endif()
# Cyphal/CAN (drivers/cyphal, drivers/link) and apace-can.
apace_test_if(apace_autopilot_link cyphal_test SOURCES cyphal_test.cpp DEPS apace::autopilot_link apace_test_support)
apace_test_if(apace_autopilot_link cyphal_property_test SOURCES cyphal_property_test.cpp DEPS apace::cyphal apace_test_support TIMEOUT 120)
if(TARGET apace-can)
  apace_test(apace_can_test SOURCES apace_can_test.cpp DEPS apace::autopilot_link apace_test_support LABELS integration TIMEOUT 120)
  add_dependencies(apace_can_test apace-can)
endif()

# Real-time runtime (rt/).
apace_test_if(apace_rt rt_messages_test SOURCES rt_messages_test.cpp DEPS apace::rt)
apace_test_if(apace_rt_processes rt_runtime_test SOURCES rt_runtime_test.cpp DEPS apace::rt_processes)
apace_test_if(apace_rt rt_dds_test SOURCES rt_dds_test.cpp DEPS apace::rt TIMEOUT 60)
apace_test_if(apace_rt_processes rt_node_runner_test SOURCES rt_node_runner_test.cpp DEPS apace::rt_processes TIMEOUT 60)
apace_test_if(apace_rt_processes rt_clocked_loop_test SOURCES rt_clocked_loop_test.cpp DEPS apace::rt_processes TIMEOUT 60)
apace_test_if(apace_rt_processes rt_guidance_messages_test SOURCES rt_guidance_messages_test.cpp DEPS apace::rt_processes)
apace_test_if(apace_rt rt_log_test SOURCES rt_log_test.cpp DEPS apace::rt apace_test_support Threads::Threads)
apace_test_if(apace_rt rt_alloc_test SOURCES rt_alloc_test.cpp DEPS apace::rt apace_test_support TIMEOUT 60)
if(NOT APACE_SANITIZER)
  apace_test_if(apace_rt rt_loop_timing_test SOURCES rt_loop_timing_test.cpp DEPS apace::rt LABELS timing TIMEOUT 60)
endif()
if(TARGET apace-setpoint AND TARGET apace-vio AND TARGET apace-planner)
  apace_test(rt_processes_test SOURCES rt_processes_test.cpp DEPS apace::rt LABELS integration TIMEOUT 90)
  add_dependencies(rt_processes_test apace-setpoint apace-vio apace-planner apace-launch)
  if(NOT APACE_SANITIZER)
    # The deadline/rate half of the planner-killed run (tests/README.md: sanitizer runs).
    apace_test(rt_processes_timing_test SOURCES rt_processes_timing_test.cpp DEPS apace::rt LABELS timing TIMEOUT 90)
    add_dependencies(rt_processes_timing_test apace-setpoint apace-vio apace-planner)
  endif()
  apace_test(rt_shm_test SOURCES rt_shm_test.cpp DEPS apace::rt_processes apace_test_support LABELS integration TIMEOUT 120 RESOURCE_LOCK roudi)
  add_dependencies(rt_shm_test apace-setpoint apace-vio apace-planner apace-goal)
  # Cross builds start the target's iox-roudi from the sysroot (rt_shm_test.cpp says why).
  target_compile_definitions(rt_shm_test PRIVATE APACE_TEST_SYSROOT="${CMAKE_SYSROOT}")
endif()
# apace-vio's visual odometry (calibration, frame sources, VO source) and the HIL loop.
if(TARGET apace_rt_vio AND TARGET apace_hil)
  apace_test(vio_source_test SOURCES vio_source_test.cpp DEPS apace::rt_vio apace::hil apace_test_support)
  apace_test(vio_source_alloc_test SOURCES vio_source_alloc_test.cpp DEPS apace::rt_vio apace::hil apace_test_support)
  apace_test(v4l2_capture_test SOURCES v4l2_capture_test.cpp DEPS apace::rt_vio apace_test_support)
endif()
if(TARGET apace-sim AND TARGET apace-vio AND TARGET apace-planner AND TARGET apace-setpoint AND TARGET apace-goal)
  apace_test(hil_loop_test SOURCES hil_loop_test.cpp DEPS apace::rt apace::hil LABELS integration TIMEOUT 120)
  add_dependencies(hil_loop_test apace-sim apace-vio apace-planner apace-setpoint apace-goal)
  # apace-vio's node under the allocation guard, over shared memory (shm_support.hpp).
  apace_test(vio_node_guard_test SOURCES vio_node_guard_test.cpp DEPS apace::rt_vio apace_test_support
    LABELS integration TIMEOUT 120 RESOURCE_LOCK roudi)
  add_dependencies(vio_node_guard_test apace-sim apace-planner apace-setpoint apace-goal)
  target_compile_definitions(vio_node_guard_test PRIVATE APACE_TEST_SYSROOT="${CMAKE_SYSROOT}")
endif()
if(TARGET apace-planner AND TARGET apace-setpoint AND TARGET apace-goal)
  apace_test(rt_flight_state_process_test SOURCES rt_flight_state_process_test.cpp DEPS apace::rt LABELS integration TIMEOUT 120)
  add_dependencies(rt_flight_state_process_test apace-planner apace-setpoint apace-goal)
endif()

# Packaging: staged install, systemd units, Debian package (needs every process built).
find_program(APACE_SYSTEMD_ANALYZE systemd-analyze)
if(TARGET apace-planner AND TARGET apace-setpoint AND TARGET apace-vio AND TARGET apace-plan AND APACE_SYSTEMD_ANALYZE)
  apace_test(packaging_test SOURCES packaging_test.cpp LABELS integration TIMEOUT 300)
  target_compile_definitions(packaging_test PRIVATE APACE_CMAKE_COMMAND="${CMAKE_COMMAND}"
                                                    APACE_CPACK_COMMAND="${CMAKE_CPACK_COMMAND}")
  add_dependencies(packaging_test apace-planner apace-setpoint apace-vio apace-plan apace-profile)
endif()

# apace-setpoint -> autopilot links (drivers/setpoint_link): Cyphal over the virtual bus.
if(TARGET apace_setpoint_link AND TARGET apace-can AND TARGET apace-setpoint)
  apace_test(setpoint_link_test SOURCES setpoint_link_test.cpp DEPS apace::setpoint_link apace_test_support
    LABELS integration TIMEOUT 120)
  add_dependencies(setpoint_link_test apace-can apace-setpoint apace-vio)
endif()
if(TARGET apace_px4_link AND APACE_BUILD_TESTS)
  # Stands where PX4 + the uXRCE-DDS agent would (setpoint_link_test starts it).
  add_executable(px4_peer support/px4_peer_main.cpp)
  set_target_properties(px4_peer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  target_link_libraries(px4_peer PRIVATE apace::px4_link)
  apace_warnings(px4_peer)
  if(TARGET setpoint_link_test)
    add_dependencies(setpoint_link_test px4_peer)
  endif()
endif()
# MCAP logs (hil/): writer/reader; message types, recorder, recovery, replay; the reference reader.
apace_test_if(apace_mcap mcap_test SOURCES mcap_test.cpp DEPS apace::mcap)
apace_test_if(apace_hil_log mcap_log_test SOURCES mcap_log_test.cpp DEPS apace::hil_log TIMEOUT 120)
if(TARGET apace_hil_log)
  # Runs node on tests/mcap_js/read_mcap.mjs (packages: scripts/install-deps).
  apace_test(mcap_conformance_test SOURCES mcap_conformance_test.cpp DEPS apace::hil_log LABELS integration TIMEOUT 120)
endif()
# Deterministic replay: tests/data/lockstep_flight.mcap through apace-planner + apace-setpoint.
if(TARGET apace-replay AND TARGET apace-planner AND TARGET apace-setpoint AND TARGET apace-vio)
  apace_test(lockstep_replay_test SOURCES lockstep_replay_test.cpp DEPS apace::rt apace::hil apace::hil_log LABELS integration TIMEOUT 420)
  add_dependencies(lockstep_replay_test apace-replay apace-planner apace-setpoint apace-vio apace-log)
endif()
if(TARGET apace-record AND TARGET apace-log AND TARGET apace-replay)
  apace_test(mcap_record_test SOURCES mcap_record_test.cpp DEPS apace::hil_log LABELS integration TIMEOUT 120)
  add_dependencies(mcap_record_test apace-record apace-log apace-replay)
endif()
# apace-hil: the report on synthetic logs (unit) and the closed-loop HIL acceptance run (hil).
apace_test_if(apace_hil_run hil_report_test SOURCES hil_report_test.cpp DEPS apace::hil_run yaml-cpp TIMEOUT 60)
if(TARGET apace-hil)
  # One paper-room flight at 2 m/s with the whole stack: ~1-2 min on the shared 2-core machine.
  apace_test(hil_sim_test SOURCES hil_sim_test.cpp LABELS hil TIMEOUT 480 RUN_SERIAL)
  add_dependencies(hil_sim_test apace-hil)
endif()
apace_test_if(apace_worlds agility_term_test SOURCES agility_term_test.cpp
  DEPS apace::worlds apace::validation apace::planner apace_test_support)

# No function of a process body over 80 lines (scripts/check-function-size: clang-tidy's
# readability-function-size on this build's compile_commands.json). Host builds only.
if(NOT CMAKE_CROSSCOMPILING AND NOT APACE_SANITIZER)
  add_test(NAME FunctionSize.ProcessBodiesUnder80Lines
    COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-function-size ${PROJECT_BINARY_DIR})
  set_tests_properties(FunctionSize.ProcessBodiesUnder80Lines PROPERTIES LABELS lint TIMEOUT 300)
endif()

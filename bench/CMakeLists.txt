# Benchmarks and profiling commands; each lands in <build>/bin (apace_executable).
if(TARGET apace_planner)
  apace_executable(apace-bench SOURCES planning_bench.cpp trace_bench.cpp
    DEPS apace::planner apace::scenario apace::tracing benchmark::benchmark WITH_SOURCE_DIR)
endif()
if(TARGET apace_hil)
  apace_executable(apace-render-bench SOURCES render_bench.cpp rectify_bench.cpp vo_bench.cpp window_bench.cpp
    DEPS apace::hil apace::vio apace::planner benchmark::benchmark WITH_SOURCE_DIR)
  # window_bench.cpp flies the synthetic trajectory of the IMU tests (header-only ground truth).
  target_include_directories(apace-render-bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
endif()
if(TARGET apace_cyphal)
  apace_executable(apace-can-bench SOURCES cyphal_bench.cpp DEPS apace::cyphal benchmark::benchmark)
endif()
if(TARGET apace_rt_processes)
  apace_executable(apace-latency SOURCES latency_main.cpp DEPS apace::rt_processes WITH_SOURCE_DIR)
endif()
if(TARGET apace_hil_log AND TARGET apace-record)
  # CPU of apace-record at 30 Hz stereo (a profiling command, not a unit test).
  apace_executable(apace-record-bench SOURCES record_bench_main.cpp DEPS apace::rt apace::mcap WITH_SOURCE_DIR)
  add_dependencies(apace-record-bench apace-record)
endif()

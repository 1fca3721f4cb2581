# MCAP logs (no OpenCV needed): writer/reader over libzstd, liblz4 and zlib's CRC-32.
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(ZSTD QUIET IMPORTED_TARGET libzstd)
  pkg_check_modules(LZ4 QUIET IMPORTED_TARGET liblz4)
endif()
find_package(ZLIB QUIET)
if(ZSTD_FOUND AND LZ4_FOUND AND ZLIB_FOUND)
  apace_library(mcap SOURCES src/mcap_records.cpp src/mcap_compression.cpp src/mcap_writer.cpp src/mcap_reader.cpp
    DEPS apace::core PkgConfig::ZSTD PkgConfig::LZ4 ZLIB::ZLIB)
else()
  message(WARNING "hil/: libzstd, liblz4 or zlib not found (scripts/install-deps): MCAP logging is not built")
endif()

# ROS 2 side of the logs: topic table, ros2msg schemas generated from rt/msg/ros2/*.msg,
# CDR through Cyclone, the DDS recorder and replayer, and the apace-log commands.
if(TARGET apace_mcap AND TARGET apace_rt_processes)
  file(GLOB ros2_msgs ${PROJECT_SOURCE_DIR}/rt/msg/ros2/*.msg)
  set(schemas_cpp ${CMAKE_CURRENT_BINARY_DIR}/ros2_schemas.cpp)
  add_custom_command(OUTPUT ${schemas_cpp}
    COMMAND ${CMAKE_COMMAND} -DMSG_DIR=${PROJECT_SOURCE_DIR}/rt/msg/ros2 -DOUT=${schemas_cpp}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/ros2_schemas.cmake
    DEPENDS ${ros2_msgs} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/ros2_schemas.cmake
    COMMENT "ros2msg schemas from rt/msg/ros2/*.msg")
  apace_library(hil_log SOURCES ${schemas_cpp} src/log_topics.cpp src/log_tools.cpp src/recorder.cpp src/record_node.cpp src/replayer.cpp src/lockstep_conductor.cpp src/synthetic_log.cpp
    DEPS apace::mcap apace::rt_processes Threads::Threads)
endif()

if(APACE_FUZZ AND TARGET apace_mcap)
  add_subdirectory(fuzz)
endif()

# Estimator metrics shared by the evaluation and the HIL report (Eigen only).
apace_library(hil_metrics SOURCES src/relative_pose_error.cpp DEPS Eigen3::Eigen)
# Simulation and evaluation: renderer, vehicle, closed-loop evaluation (needs OpenCV).
if(OpenCV_FOUND AND TARGET apace_planner AND TARGET apace_vio)
  apace_library(hil SOURCES src/renderer.cpp src/textures.cpp src/vehicle.cpp src/imu_sim.cpp src/evaluation.cpp
    DEPS apace::hil_metrics apace::vio apace::planner apace::scenario apace::visibility apace::core Threads::Threads ${OpenCV_LIBS})
endif()
# The renderer's per-pixel span and noise loops vectorise at -O3 (GCC's -O2 vectorises only
# trivially counted loops); the image is the same either way (no fast-math).
if(TARGET apace_hil)
  set_source_files_properties(src/renderer.cpp PROPERTIES COMPILE_OPTIONS "$<$<NOT:$<CONFIG:Debug>>:-O3>")
endif()
# apace-sim's body: the simulator as a real-time process (DDS through rt/).
if(TARGET apace_hil AND TARGET apace_rt_processes)
  apace_library(hil_sim SOURCES src/sim_node.cpp DEPS apace::hil apace::rt_processes apace::autopilot_link)
endif()
# apace-hil: the HIL run report (MCAP log -> metrics, JSON/Markdown, OpenCV plots) and the runs.
if(TARGET apace_hil_log AND OpenCV_FOUND)
  apace_library(hil_report SOURCES src/hil_report.cpp src/hil_report_write.cpp src/hil_plots.cpp
    DEPS apace::hil_log apace::hil_metrics ${OpenCV_LIBS})
  if(TARGET apace_scenario AND TARGET apace_planner)
    apace_library(hil_run SOURCES src/hil_run.cpp DEPS apace::hil_report apace::rt_processes apace::scenario apace::planner)
  endif()
endif()

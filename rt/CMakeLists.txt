# Real-time runtime (see rt/README.md). Needs Debian's cyclonedds-dev (ddsc, idlc).
if(CMAKE_CROSSCOMPILING)
  # The arm64 sysroot (scripts/install-deps --cross arm64) does not carry Cyclone DDS yet: the
  # target build then leaves rt/ and everything that needs it out, with a warning.
  find_package(CycloneDDS QUIET)
  if(NOT CycloneDDS_FOUND)
    message(WARNING "rt/: Cyclone DDS not found in the sysroot: the real-time processes are not built for the target")
    return()
  endif()
else()
  find_package(CycloneDDS REQUIRED)
endif()

# Message types: rt/msg/apace_msgs.idl compiled by idlc (C backend, final extensibility).
idlc_generate(TARGET apace_msgs_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/msg/apace_msgs.idl
  DEFAULT_EXTENSIBILITY final)
# The generated apace_msgs.c is compiled once, here: apace_msgs_idl carries it as an INTERFACE
# source, so it is linked PRIVATE (a PUBLIC link would compile it into every consumer).
add_library(apace_msgs STATIC)
target_link_libraries(apace_msgs PRIVATE apace_msgs_idl PUBLIC CycloneDDS::ddsc)
target_include_directories(apace_msgs PUBLIC ${CMAKE_CURRENT_BINARY_DIR})

# Transport and runtime: DDS wrappers, QoS table, RouDi probe, syscalls, scheduling, loops.
apace_library(rt SOURCES src/dds.cpp src/qos.cpp src/shm_probe.cpp src/syscall.cpp src/v4l2_syscalls.cpp
  src/v4l2_capture.cpp
  src/histogram.cpp src/periodic_loop.cpp src/schedule.cpp src/messages.cpp src/guidance_messages.cpp src/rt_log.cpp
  DEPS apace_msgs apace::guidance apace::core Threads::Threads)

# Process bodies (mains in apps/ are thin): planner, setpoint publisher, launcher, the
# simulated odometry source.
apace_library(rt_processes SOURCES src/process_config.cpp src/process_common.cpp src/clocked_loop.cpp src/odometry_source.cpp src/trajectory_message.cpp src/launcher.cpp
  src/node_runner.cpp src/planner_node.cpp src/setpoint_node.cpp src/setpoint_sink.cpp
  DEPS apace::rt apace::planner apace::scenario apace::tracing)

# apace-vio's body: the odometry sources (simulated, and visual odometry = modules/vio StereoVo
# on stereo pairs from DDS, a directory or a V4L2 camera). The only rt/ library that uses
# OpenCV (through modules/vio); without OpenCV apace-vio is not built.
if(TARGET apace_vio)
  apace_library(rt_vio SOURCES src/stereo_frame_source.cpp src/v4l2_frame_source.cpp src/visual_odometry_source.cpp src/vio_node.cpp
    DEPS apace::rt_processes apace::vio ${OpenCV_LIBS})
else()
  message(WARNING "rt/: OpenCV not found: apace-vio (visual odometry) is not built")
endif()

# Autopilot links. cyphal: the Cyphal/CAN v1.0 protocol (pure: no sockets, no allocation after
# configure). link: CAN sockets (SocketCAN, Unix virtual bus), frame conversions, AutopilotLink.
# px4: the PX4 uXRCE-DDS backend. setpoint_link: apace-setpoint's SetpointSink over the links.
add_subdirectory(cyphal)
add_subdirectory(link)
# Backends and glue that need rt/ (Cyclone DDS): absent where rt/ is not built.
if(TARGET apace_rt)
  add_subdirectory(px4)
  add_subdirectory(setpoint_link)
endif()

option(APACE_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
if(APACE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "APACE_FUZZ=ON needs clang (-fsanitize=fuzzer); use the fuzz preset")
  endif()
  add_subdirectory(cyphal/fuzz)
endif()

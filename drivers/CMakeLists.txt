# Autopilot links. cyphal: the Cyphal/CAN v1.0 protocol (pure: no sockets, no allocation after
# configure). link: CAN sockets (SocketCAN, Unix virtual bus), frame conversions, AutopilotLink.
add_subdirectory(cyphal)
add_subdirectory(link)

option(APACE_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
if(APACE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "APACE_FUZZ=ON needs clang (-fsanitize=fuzzer); use the fuzz preset")
  endif()
  add_subdirectory(cyphal/fuzz)
endif()

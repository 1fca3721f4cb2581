# PX4 uXRCE-DDS backend: PX4 v1.15's messages (msg/px4_msgs.idl, compiled by idlc like rt/msg)
# and Px4Link over rt's Cyclone DDS wrappers.
find_package(CycloneDDS REQUIRED)  # imported targets and idlc_generate are per directory
idlc_generate(TARGET apace_px4_msgs_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/msg/px4_msgs.idl
  DEFAULT_EXTENSIBILITY final)
# The generated px4_msgs.c is compiled once, here (see rt/CMakeLists.txt for why PRIVATE).
add_library(apace_px4_msgs STATIC)
target_link_libraries(apace_px4_msgs PRIVATE apace_px4_msgs_idl PUBLIC CycloneDDS::ddsc)
target_include_directories(apace_px4_msgs PUBLIC ${CMAKE_CURRENT_BINARY_DIR})

apace_library(px4_link SOURCES src/px4_link.cpp DEPS apace_px4_msgs apace::autopilot_link apace::rt)

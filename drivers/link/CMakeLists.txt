apace_library(autopilot_link SOURCES src/can_socket.cpp src/cyphal_link.cpp DEPS apace::cyphal)

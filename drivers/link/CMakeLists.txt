apace_library(autopilot_link SOURCES src/can_socket.cpp src/cyphal_link.cpp src/cyphal_autopilot.cpp DEPS apace::cyphal)

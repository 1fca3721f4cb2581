# rt's SetpointSink over the autopilot links, and the factory apace-setpoint's main passes in.
apace_library(setpoint_link SOURCES src/setpoint_link.cpp DEPS apace::px4_link apace::autopilot_link apace::rt_processes)

apace_library(guidance SOURCES src/trajectory_view.cpp src/trajectory_sampler.cpp src/braking_stop.cpp
  src/setpoint_generator.cpp src/flight_state.cpp src/plan_start.cpp src/plan_decision.cpp
  DEPS apace::planner apace::bspline apace::core)

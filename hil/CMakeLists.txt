# Simulation and evaluation: renderer, vehicle, closed-loop evaluation (needs OpenCV).
if(OpenCV_FOUND AND TARGET apace_planner AND TARGET apace_vio)
  apace_library(hil SOURCES src/renderer.cpp src/textures.cpp src/vehicle.cpp src/evaluation.cpp
    DEPS apace::vio apace::planner apace::scenario apace::visibility apace::core Threads::Threads ${OpenCV_LIBS})
endif()

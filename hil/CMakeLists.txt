# Simulation and evaluation: renderer, vehicle, closed-loop evaluation (needs OpenCV).
if(OpenCV_FOUND AND TARGET apace_planner AND TARGET apace_vio)
  apace_library(hil SOURCES src/renderer.cpp src/textures.cpp src/vehicle.cpp src/evaluation.cpp
    DEPS apace::vio apace::planner apace::scenario apace::visibility apace::core Threads::Threads ${OpenCV_LIBS})
endif()
# apace-sim's body: the simulator as a real-time process (DDS through rt/).
if(TARGET apace_hil AND TARGET apace_rt_processes)
  apace_library(hil_sim SOURCES src/sim_process.cpp DEPS apace::hil apace::rt_processes)
endif()

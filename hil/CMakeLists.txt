# Simulation and evaluation: renderer, vehicle, closed-loop evaluation (needs OpenCV).
if(OpenCV_FOUND AND TARGET apace_planner AND TARGET apace_vio)
  apace_library(hil SOURCES src/renderer.cpp src/textures.cpp src/vehicle.cpp src/evaluation.cpp
    DEPS apace::vio apace::planner apace::scenario apace::visibility apace::core Threads::Threads ${OpenCV_LIBS})
endif()
# The renderer's per-pixel span and noise loops vectorise at -O3 (GCC's -O2 vectorises only
# trivially counted loops); the image is the same either way (no fast-math).
if(TARGET apace_hil)
  set_source_files_properties(src/renderer.cpp PROPERTIES COMPILE_OPTIONS "$<$<NOT:$<CONFIG:Debug>>:-O3>")
endif()
# apace-sim's body: the simulator as a real-time process (DDS through rt/).
if(TARGET apace_hil AND TARGET apace_rt_processes)
  apace_library(hil_sim SOURCES src/sim_process.cpp DEPS apace::hil apace::rt_processes)
endif()

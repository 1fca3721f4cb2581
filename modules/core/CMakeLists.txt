apace_library(core SOURCES src/error.cpp src/monotonic_clock.cpp src/rng.cpp src/yaml_reader.cpp DEPS Eigen3::Eigen yaml-cpp)

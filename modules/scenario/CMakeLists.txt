apace_library(scenario SOURCES src/scenario.cpp src/features.cpp src/scenario_writer.cpp src/exact_geometry.cpp DEPS apace::core Eigen3::Eigen)

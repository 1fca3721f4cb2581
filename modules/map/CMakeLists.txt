apace_library(map SOURCES src/occupancy_grid.cpp src/esdf.cpp src/line_of_sight.cpp DEPS apace::core Eigen3::Eigen)

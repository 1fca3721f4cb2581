apace_library(perception_cost SOURCES src/pair_feature_sets.cpp src/perception_cost_config.cpp
  src/vertical_covisibility_cost.cpp src/parallax_cost.cpp
  DEPS apace::position_opt apace::visibility apace::features apace::map apace::bspline apace::core)

apace_library(features SOURCES src/voxel_downsample.cpp src/feature_cloud.cpp src/stratified_subset.cpp
  DEPS apace::core Eigen3::Eigen)

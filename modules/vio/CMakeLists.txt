if(OpenCV_FOUND AND Ceres_FOUND)
  apace_library(vio SOURCES src/stereo_vo.cpp src/motion_prior.cpp src/sliding_window_ba.cpp src/camera_calibration.cpp
                src/stereo_rectification.cpp DEPS apace::core Eigen3::Eigen Ceres::ceres ${OpenCV_LIBS})
endif()

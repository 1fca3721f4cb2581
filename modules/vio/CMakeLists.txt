if(OpenCV_FOUND)
  apace_library(vio SOURCES src/stereo_vo.cpp src/camera_calibration.cpp src/stereo_rectification.cpp DEPS apace::core Eigen3::Eigen ${OpenCV_LIBS})
endif()

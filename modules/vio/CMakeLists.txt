if(OpenCV_FOUND AND Ceres_FOUND)
  apace_library(vio SOURCES src/stereo_vo.cpp src/stereo_vo_front_end.cpp src/stereo_vo_back_end.cpp src/motion_prior.cpp src/sliding_window_ba.cpp src/marginalization.cpp src/back_end_job.cpp
                src/async_back_end.cpp src/pose_covariance.cpp src/imu_preintegration.cpp src/imu_factor.cpp src/imu_sample_buffer.cpp src/gyro_integrator.cpp src/camera_calibration.cpp src/stereo_rectification.cpp
                DEPS apace::core Eigen3::Eigen Ceres::ceres Threads::Threads ${OpenCV_LIBS})
endif()

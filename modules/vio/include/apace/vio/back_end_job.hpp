#pragma once
// One keyframe's work for the VO's back end and what comes back: the keyframe and its
// observations in, the window's solve and the keyframe's pose and landmarks after it out.
// run_back_end_job() is the solve itself, called inline (lock-step, evaluation) or on the
// back end's own thread (async_back_end.hpp).
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include "apace/vio/sliding_window_ba.hpp"

namespace apace {

struct BackEndJob {
  std::int64_t keyframe_id = 0;
  Eigen::Isometry3d T_world_cam = Eigen::Isometry3d::Identity();
  std::vector<BaObservation> observations;
  std::vector<std::pair<std::int64_t, Eigen::Vector3d>> initial_landmarks;  // first estimates of the observed landmarks
  std::uint64_t epoch = 0;  // the VO's map epoch when the job was made (a loss starts a new one)
  std::optional<KeyframeImu> imu;  // with the IMU fused: the keyframe's motion
};

struct BackEndResult {
  std::int64_t keyframe_id = 0;
  std::uint64_t epoch = 0;
  BaSummary summary;
  bool usable = false;                                     // a solution with landmarks
  Eigen::Isometry3d T_before = Eigen::Isometry3d::Identity();  // the keyframe's pose in the job
  Eigen::Isometry3d T_after = Eigen::Isometry3d::Identity();   // and after the solve
  std::vector<std::pair<std::int64_t, Eigen::Vector3d>> landmarks;  // the window's landmarks after the solve, by id
  bool has_imu_state = false;
  KeyframeImuState imu_state;  // the keyframe's velocity and biases after the solve (with the IMU fused)
};

BackEndResult run_back_end_job(SlidingWindowBa& ba, const BackEndJob& job);

}  // namespace apace

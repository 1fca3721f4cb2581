// One keyframe through the sliding window (see back_end_job.hpp).
#include "apace/vio/back_end_job.hpp"

#include <algorithm>
#include <unordered_map>

namespace apace {

BackEndResult run_back_end_job(SlidingWindowBa& ba, const BackEndJob& job) {
  BackEndResult r;
  r.keyframe_id = job.keyframe_id;
  r.epoch = job.epoch;
  r.T_before = job.T_world_cam;
  const std::unordered_map<std::int64_t, Eigen::Vector3d> initial(job.initial_landmarks.begin(), job.initial_landmarks.end());
  ba.add_keyframe(job.keyframe_id, job.T_world_cam, job.observations, initial, job.imu ? &*job.imu : nullptr);
  r.summary = ba.solve();
  r.usable = r.summary.usable && r.summary.landmarks > 0 && ba.keyframe_pose(job.keyframe_id, &r.T_after) &&
             r.T_after.matrix().allFinite();
  if (!r.usable) return r;
  r.has_imu_state = ba.keyframe_imu_state(job.keyframe_id, &r.imu_state) && r.imu_state.velocity_world_mps.allFinite() &&
                    r.imu_state.bias.accel_mps2.allFinite() && r.imu_state.bias.gyro_radps.allFinite();
  r.landmarks.assign(ba.landmarks().begin(), ba.landmarks().end());
  std::sort(r.landmarks.begin(), r.landmarks.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  return r;
}

}  // namespace apace

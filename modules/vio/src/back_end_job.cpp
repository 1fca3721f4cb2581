// One keyframe through the sliding window (see back_end_job.hpp).
#include "apace/vio/back_end_job.hpp"

namespace apace {

BackEndResult run_back_end_job(SlidingWindowBa& ba, const BackEndJob& job) {
  BackEndResult r;
  r.keyframe_id = job.keyframe_id;
  r.epoch = job.epoch;
  r.T_before = job.T_world_cam;
  ba.add_keyframe(job.keyframe_id, job.T_world_cam, job.observations, job.initial_landmarks);
  r.summary = ba.solve();
  r.usable = r.summary.usable && r.summary.landmarks > 0 && ba.keyframe_pose(job.keyframe_id, &r.T_after) &&
             r.T_after.matrix().allFinite();
  if (!r.usable) return r;
  for (const BaObservation& o : job.observations) {
    Eigen::Vector3d x;
    if (ba.landmark(o.landmark_id, &x)) r.landmarks.emplace_back(o.landmark_id, x);
  }
  return r;
}

}  // namespace apace

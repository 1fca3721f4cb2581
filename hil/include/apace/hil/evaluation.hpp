#pragma once
// Closed-loop evaluation of one planned trajectory: the simulated quadrotor tracks it from
// its own (true) state, the stereo camera renders the scene from the simulated pose at the
// scenario's camera rate, and the stereo VO estimates the pose from those pixels only.
//
// Metrics of a run (body position, estimate = VO left-camera pose through the rig extrinsic):
//   rmse_m        RMSE of |p_est - p_true| over the camera frames after the VO's initialization
//                 (initializing frames have no estimate; the VO's frame is anchored at the true
//                 pose of the frame that starts its map; init_s says how long that took)
//   goal_error_m  |p_est - p_true| at the end of the flight: the vehicle follows the truth
//                 (like the paper's motion-capture flights), so this is the distance by which
//                 a vehicle flying on the estimate would miss the goal, to first order
//   fail          goal_error_m > fail_goal_error_m, or the VO lost for longer than
//                 fail_lost_s in one stretch (lost-state policy: see vio/stereo_vo.hpp)
//   rpe_*         relative pose error over 1, 5 and 10 m of true path (relative_pose_error.hpp)
//   wrong inliers PnP inlier tracks whose pixel is more than wrong_track_px away from where
//                 the true pose puts their true 3D point (from the renderer's depth at the
//                 pixel where the track was created), or whose point is occluded there
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "apace/core/error.hpp"
#include "apace/hil/relative_pose_error.hpp"
#include "apace/hil/renderer.hpp"
#include "apace/hil/vehicle.hpp"
#include "apace/planner/trajectory.hpp"
#include "apace/scenario/scenario.hpp"
#include "apace/hil/imu_sim.hpp"
#include "apace/vio/stereo_vo.hpp"

namespace apace {

struct EvalConfig {
  RenderConfig render;          // texture_seed is the scene texture; noise comes from the run seed
  StereoRig rig;
  StereoVoConfig vo;            // intrinsics and baseline are overwritten from camera and rig
  VehicleParams vehicle;
  ControllerGains gains;
  double sim_dt_s = 0.002;      // vehicle integration step
  double settle_s = 0.5;        // hover at the goal after the trajectory's end
  double fail_goal_error_m = 10.0;
  double fail_lost_s = 1.0;
  double wrong_track_px = 2.0;
  // Motion blur: exposure time centred on each frame's time; the camera moves along the
  // vehicle's velocity and body rates during it (render.blur_subframes sub-frames). 0: off.
  double exposure_s = 0.0;
  // The simulated IMU (imu_sim.hpp, one sample per vehicle step) given to the VO: off (the
  // paper's protocol, Table I), gyro (its rates turn the prediction), fused (StereoVoConfig::imu:
  // accelerometer and gyroscope in the back end too).
  enum class Imu { kOff, kGyro, kFused };
  Imu imu = Imu::kOff;
  ImuNoiseConfig imu_noise;  // its rate_hz is replaced by the vehicle step's
};

struct RunSample {
  double t_s = 0.0;
  Eigen::Vector3d p_true = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_est = Eigen::Vector3d::Zero();
  double yaw_true_rad = 0.0;
  bool initializing = false;  // the VO had no map yet: not an estimate, not in the RMSE
  bool lost = false;
  bool rejected_jump = false;
  int tracked = 0;
  int matched = 0;
  int wrong_inliers = 0;
};

struct RunResult {
  std::uint64_t seed = 0;
  std::vector<RunSample> samples;  // one per camera frame
  double rmse_m = 0.0;
  double goal_error_m = 0.0;
  double max_lost_s = 0.0;         // longest lost stretch
  double lost_s = 0.0;             // total lost time
  double init_s = 0.0;             // time before the VO's first map (initializing frames)
  bool fail = false;
  std::string fail_reason;         // "goal_error", "lost", "never_initialized", "" when not failed
  RelativePoseError rpe_1m, rpe_5m, rpe_10m;
  double vo_front_max_s = 0.0, vo_back_max_s = 0.0;  // slowest frame of the VO's front and back end
  double vo_front_s = 0.0, vo_back_s = 0.0;          // summed over the frames
  long long inliers = 0;           // PnP inlier tracks over all frames
  long long wrong_inliers = 0;
  int rejected_jumps = 0;          // measured poses the VO's motion prior rejected
  int relocalizations = 0;         // losses the VO recovered from against its map from before
  int back_end_rejections = 0;     // back-end results beyond the prior's frame gate (not applied)
  // Consistency of the VO's published position covariance (body, all estimated frames): the
  // normalized estimation error squared e^T P^-1 e summed (3 on average when consistent), and
  // how many frames fall within its 99 % chi-square bound (3 dof: 11.34).
  long long nees_frames = 0, nees_within_99 = 0;
  double nees_sum = 0.0;
  double render_s = 0.0, vo_s = 0.0, sim_s = 0.0;  // wall time spent
  double wrong_inlier_share() const noexcept {
    return inliers > 0 ? static_cast<double>(wrong_inliers) / static_cast<double>(inliers) : 0.0;
  }
};

// One seeded flight: the seed draws the vehicle's disturbance and the image noise. Errors: an
// empty trajectory, a bad configuration, or a vehicle that leaves the room.
Result<RunResult> run_closed_loop(const Scenario& scenario, const Trajectory& trajectory, const EvalConfig& config,
                                  std::uint64_t seed);

// Summary over runs: fails counted, averages and sample standard deviations over the runs
// that did not fail (NaN when all failed).
struct RunStatistics {
  int runs = 0;
  int fail = 0;
  double ge_avg_m = 0.0, ge_std_m = 0.0, rmse_avg_m = 0.0, rmse_std_m = 0.0;
  double wrong_inlier_share = 0.0;  // pooled over all runs (failed ones too)
  double mean_matched = 0.0;        // over all frames of all runs
  double lost_share = 0.0;          // lost frames / frames, all runs
  int rejected_jumps = 0;           // summed over all runs
  int relocalizations = 0;          // summed over all runs
  int back_end_rejections = 0;      // summed over all runs
  double nees_mean = 0.0;           // position NEES over all estimated frames of all runs (3: consistent)
  double nees_99_share = 0.0;       // share of those frames within the 99 % bound (0.99: consistent)
  // Mean over the runs that did not fail of each run's mean RPE (NaN: none, or no segment).
  double rpe_1m = 0.0, rpe_5m = 0.0, rpe_10m = 0.0;
  double vo_front_ms = 0.0, vo_back_ms = 0.0;  // per frame, all runs
  double vo_back_max_ms = 0.0;                 // slowest back-end solve of all runs
  double init_s = 0.0;                         // mean time to the VO's first map
};
RunStatistics summarize_runs(const std::vector<RunResult>& runs);

}  // namespace apace

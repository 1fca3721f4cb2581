#pragma once
// Sliding-window bundle adjustment of the stereo VO's back end (Ceres Solver): the last
// window_keyframes keyframe poses and the landmarks they observe, refined by robust (Huber)
// reprojection costs in the left camera, plus the right camera's column where a keyframe
// matched the landmark in stereo (rectified pair: same row, baseline along +x). Landmarks
// with one mono observation in the window (and no prior) cannot be placed and are left out.
//
// Fixed-lag smoothing (marginalize = false, the default): the oldest keyframe of the window is
// held constant (the gauge), and a keyframe leaving the window is dropped with its
// observations; the window's oldest pose carries what the dropped ones knew.
//
// Marginalization (marginalize = true): add_keyframe() keeps one keyframe more than the
// window until solve() has estimated the new one; solve() then marginalizes the oldest at that
// solution (marginalization.hpp): its pose, the landmarks no keyframe left in the window
// observes, its observations and the previous prior become a prior on the landmarks it shares
// with the window (never on poses: the marginalized pose is the only one those terms touch).
// - Gauge: the oldest keyframe is held constant only while there is no prior. The first prior
//   comes from that constant pose, so it carries the world frame in the shared landmarks'
//   absolute positions, and every later prior inherits it. A prior of rank below 6 (too few
//   shared landmarks to hold the gauge) is discarded: fixed-lag until the next marginalization.
// - Bounded prior: the prior holds at most max_prior_landmarks landmarks. Those already in it
//   stay; of the other shared ones, those with the most observations left in the window are
//   taken, and the leaving keyframe's observations of the rest are dropped (information lost,
//   none invented). Observations of landmarks the last solve had not placed are dropped too.
// - The prior's landmarks are exactly ones still observed in the window; when their last
//   observer leaves they are marginalized with it, so a prior never references a landmark that
//   left. clear() drops the prior.
// - Solver: the prior couples its landmarks, so they cannot all be eliminated first: Ceres's
//   own Schur ordering (an independent set of the Hessian's graph, stable across runs)
//   eliminates the others, and the reduced system (poses, the prior's landmarks) is solved by
//   ITERATIVE_SCHUR with a Schur-Jacobi preconditioner. Without a prior the solve is the
//   fixed-lag one, bit for bit.
// - Accuracy (tests/sliding_window_ba_test.cpp): exact observations are recovered to 1 mm.
//   With 1 px noise on the VO's 5 cm stereo baseline the newest pose's rotation error is a
//   quarter below fixed-lag's (close to a full batch solve), but its translation drifts more in
//   scale (up to 1.6x fixed-lag's): the prior is linearized at landmark depths the rest of the
//   window later revises, and nothing keeps first-estimate Jacobians. (A synthetic 0.2 m
//   baseline brought both to a batch solve's accuracy.)
//
// Covariance (covariance = true): after a usable solve, the 6x6 marginal covariance of the
// newest keyframe's pose from the window's Gauss-Newton information at the solution (Huber
// weights as Ceres applies them, a pixel residual variance of 1 px^2), landmarks eliminated
// by Schur complement, in the solve's gauge (the constant oldest keyframe or the prior):
// (camera centre in the world, m^2; a small rotation phi about the world axes, true R_wc =
// Exp(phi) * estimated R_wc, rad^2), in that order. It costs about one Levenberg-Marquardt
// iteration (a relinearization of the window's terms).
//
// IMU (add_keyframe with a KeyframeImu): a keyframe carrying the preintegration from the
// window's previous keyframe links the two by an IMU cost (imu_factor.hpp) over both poses and
// velocities and the earlier one's biases, plus the biases' random walk; each such chain's
// first keyframe has a zero-mean prior on its biases of the sensor's turn-on sigma (applied at
// every solve to whichever keyframe starts the chain then: a weak prior reused, not new
// information). Velocities and biases are estimated; a new keyframe starts with the velocity
// given and the previous keyframe's biases. The gauge is unchanged (the oldest pose constant,
// or the prior): the world frame is the VO's, gravity along gravity_world_mps2 in it. With
// marginalize, a leaving keyframe's IMU cost is dropped, not marginalized. The pose covariance
// includes the IMU terms (velocities and biases eliminated with the landmarks).
//
// The solve is bounded by max_iterations and runs on one thread, so a window gives the same
// result on every run of the same build. Not real-time code: Ceres allocates.
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <limits>
#include <memory>
#include <optional>
#include <unordered_map>
#include <vector>

#include "apace/core/error.hpp"
#include "apace/vio/imu_factor.hpp"
#include "apace/vio/imu_preintegration.hpp"
#include "apace/vio/marginalization.hpp"

namespace apace {

// The IMU's terms in the window (used by keyframes that carry a preintegration). Defaults: the
// consumer MEMS class of hil/imu_sim.hpp (BMI088 / BMI055).
struct BaImuConfig {
  ImuPreintegrationNoise noise;  // white noise of the samples the VO preintegrates
  double accel_bias_walk_mps3_per_sqrt_hz = 4.0e-4;
  double gyro_bias_walk_radps2_per_sqrt_hz = 2.0e-5;
  double accel_bias_sigma_mps2 = 0.1;   // turn-on bias (1 sigma), the prior of a chain's first keyframe
  double gyro_bias_sigma_radps = 0.01;
  Eigen::Vector3d gravity_world_mps2 = Eigen::Vector3d(0.0, 0.0, -9.81);  // in the VO's world (map) frame
  ImuExtrinsics extrinsics;  // the left camera in the IMU's body frame

  Status validate() const;
};

// What a keyframe knows of its motion: the body's velocity (a first estimate) and, when the
// IMU covered the interval, the preintegration since the window's keyframe previous_keyframe_id.
struct KeyframeImu {
  Eigen::Vector3d velocity_world_mps = Eigen::Vector3d::Zero();
  std::int64_t previous_keyframe_id = -1;
  std::optional<ImuPreintegration> from_previous;
};

struct KeyframeImuState {
  Eigen::Vector3d velocity_world_mps = Eigen::Vector3d::Zero();
  ImuBias bias;
};

struct BaConfig {
  int window_keyframes = 8;    // poses in the window (>= 2)
  int max_iterations = 8;      // Levenberg-Marquardt iterations per solve
  double huber_px = 1.0;       // reprojection errors above this count linearly
  double min_depth_m = 0.2;    // observations of points nearer than this (or behind) are left out
  bool marginalize = false;    // marginalize the keyframe leaving the window instead of dropping it
  int max_prior_landmarks = 128;  // landmarks a marginalization prior may hold (bounds its cost)
  bool covariance = true;      // compute the newest keyframe's pose covariance after each solve
  BaImuConfig imu;

  Status validate() const;
};

struct StereoIntrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0, baseline_m = 0;
};

struct BaObservation {
  std::int64_t landmark_id = 0;
  Eigen::Vector2d uv_left = Eigen::Vector2d::Zero();
  double u_right = std::numeric_limits<double>::quiet_NaN();  // NaN: no stereo match in this keyframe
};

struct BaSummary {
  int keyframes = 0;
  int landmarks = 0;            // landmarks optimized
  int residual_blocks = 0;
  int imu_factors = 0;          // keyframe pairs linked by the IMU
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  bool usable = false;          // Ceres reported a usable solution
  int culled = 0;               // tracks the VO dropped after the solve (not the window's business)
  bool has_covariance = false;  // newest_pose_covariance is set (a usable solve, covariance on)
  // (camera centre in the world, rotation about the world axes), m^2 / rad^2; see the top.
  Eigen::Matrix<double, 6, 6> newest_pose_covariance = Eigen::Matrix<double, 6, 6>::Zero();
};

class SlidingWindowBa {
 public:
  static Result<SlidingWindowBa> create(const BaConfig& config, const StereoIntrinsics& camera);

  // Adds a keyframe (left-camera pose in the map frame) and its observations; the oldest
  // keyframe leaves the window when it is full (marginalizing: at the next solve()). New
  // landmark ids take `landmarks_world` as their first estimate (ids already in the window keep
  // theirs). `imu`: the keyframe's motion (see the top), or nullptr.
  void add_keyframe(std::int64_t keyframe_id, const Eigen::Isometry3d& T_world_cam,
                    const std::vector<BaObservation>& observations,
                    const std::unordered_map<std::int64_t, Eigen::Vector3d>& landmarks_world,
                    const KeyframeImu* imu = nullptr);
  BaSummary solve();
  void clear();

  // Current estimates; false when the id is not in the window.
  bool keyframe_pose(std::int64_t keyframe_id, Eigen::Isometry3d* T_world_cam) const;
  bool landmark(std::int64_t landmark_id, Eigen::Vector3d* p_world) const;
  // Velocity and biases of a keyframe that had a KeyframeImu; false otherwise.
  bool keyframe_imu_state(std::int64_t keyframe_id, KeyframeImuState* state) const;
  const std::unordered_map<std::int64_t, Eigen::Vector3d>& landmarks() const noexcept { return landmarks_; }
  int keyframes() const noexcept { return static_cast<int>(window_.size()); }
  bool has_prior() const noexcept { return prior_ != nullptr; }  // a marginalization prior holds the gauge

 private:
  struct Keyframe {
    std::int64_t id = 0;
    Eigen::Quaterniond q_cw = Eigen::Quaterniond::Identity();  // world -> camera
    Eigen::Vector3d t_cw = Eigen::Vector3d::Zero();
    std::vector<BaObservation> observations;
    bool has_motion = false;  // added with a KeyframeImu
    Eigen::Vector3d v_w = Eigen::Vector3d::Zero();
    Eigen::Matrix<double, 6, 1> bias = Eigen::Matrix<double, 6, 1>::Zero();  // accelerometer, gyroscope
    std::int64_t imu_previous_id = -1;
    std::optional<ImuPreintegration> imu_from_previous;
  };
  // The marginalization prior and its landmarks (its parameter blocks, in order).
  struct Prior {
    std::shared_ptr<const MarginalPrior> cost;
    std::vector<std::int64_t> landmark_ids;
  };
  struct SolveTerms;  // what a solve put into its problem (sliding_window_ba.cpp)
  SlidingWindowBa() = default;
  void drop_unobserved_landmarks();
  std::unordered_map<std::int64_t, int> placement_weights(std::size_t keyframes) const;
  std::vector<BaObservation> observations_to_marginalize(std::size_t solved,
                                                        const std::unordered_map<std::int64_t, int>& seen_after) const;
  void marginalize_oldest(std::size_t solved);
  void add_terms(ceres::Problem* problem, SolveTerms* terms, BaSummary* out);
  void add_imu_terms(ceres::Problem* problem, SolveTerms* terms, BaSummary* out);
  void configure_solver(ceres::Problem* problem, ceres::Solver::Options* options);
  void solve_window(BaSummary* out);
  bool newest_pose_covariance(const SolveTerms& terms, Eigen::Matrix<double, 6, 6>* covariance);

  BaConfig config_;
  StereoIntrinsics camera_;
  std::deque<Keyframe> window_;
  std::unordered_map<std::int64_t, Eigen::Vector3d> landmarks_;
  std::shared_ptr<const Prior> prior_;  // only with config_.marginalize
};

}  // namespace apace

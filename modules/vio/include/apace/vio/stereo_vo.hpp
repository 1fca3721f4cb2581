#pragma once
// Stereo visual odometry without IMU (the paper's VINS-Fusion setup with the IMU excluded,
// reduced to its visual front end and a frame-to-map PnP): per frame, feed a rectified
// grayscale stereo pair and its timestamp, get the left camera's pose, the tracked and
// matched feature counts and the lost state.
//
//   detection  corners with an ABSOLUTE minimum-eigenvalue threshold (cornerMinEigenVal),
//              3x3 non-maximum suppression and a minimum spacing, away from live tracks
//              (a relative quality level would turn sensor noise on a bare wall into corners)
//   stereo     pyramidal KLT left -> right, right -> left check, same row (|dv| small),
//              positive disparity within the depth range; depth z = fx b / disparity
//   tracking   pyramidal KLT previous -> current left; the backward pass starts from the
//              forward-tracked points; forward-backward error bounded
//   pose       solvePnPRansac (world map points -> current pixels) selects the inliers;
//              Levenberg-Marquardt on the inliers from the previous pose gives the pose
//              (a planar map has two PnP solutions; this keeps the one near the motion)
//   keyframes  when fewer than keyframe_min_matched points are matched, new corners are
//              detected and triangulated at the current pose and added to the map
//
//   prior      (motion_prior) a constant-velocity prediction from the last measured poses
//              (motion_prior.hpp): map points are projected at the predicted pose to start
//              KLT there, the refinement starts from it, and a measured pose outside its
//              gate is a rejected jump (counted, not used; the frame is lost)
//   back end   (bundle_adjustment) every keyframe (new points, or ba_keyframe_interval
//              measured frames since the last one) enters a sliding-window bundle adjustment
//              (sliding_window_ba.hpp) with its tracks' pixels and their right-image columns
//              (stereo KLT again at every keyframe). It is solved after the frame's output is made and
//              applied from the next frame on (a fixed one-frame lag, the same on every
//              machine): map points move to their refined positions, the current pose and the
//              prior follow the keyframe's correction, and tracks the window does not explain
//              (beyond ransac_reprojection_px at the keyframe) are dropped. A lost frame
//              empties the window.
//   imu        (imu, optional) IMU samples (add_imu) are kept between the keyframes given to
//              the back end; each keyframe carries their preintegration since the previous
//              one (imu_sample_buffer.hpp) and the prior's velocity as a first estimate, and
//              the window estimates velocities and biases with the poses (sliding_window_ba.hpp).
//              The preintegration is linearized at the back end's latest bias estimate. A
//              keyframe whose interval the samples do not cover has no IMU cost.
//
// Initialization: after reset() the VO is INITIALIZING (not lost) until the first stereo pair
// with min_inliers triangulated points, which starts the map at the reset pose. A caller that
// knows the pose at that moment (the evaluation's truth, a flight's autopilot) resets again
// before each frame while initializing, so the map starts where the camera really is.
//
// Lost-state policy (the same for every planner): a frame is LOST when its pose could not be
// measured: fewer than min_inliers PnP inliers, a failed PnP, a pose step above max_step_m,
// or a jump rejected by the prior. A lost frame takes the prior's prediction (which holds
// after prior.max_predict_s; without the prior: the last pose), drops all tracks and
// re-initialises the map from this frame's stereo pair at that pose, so tracking resumes as
// soon as texture returns. For relocalize_s after the last measured frame, every frame also
// tries the map from before the loss: that frame's points tracked from its image, and the
// back end's window landmarks it no longer tracked, each tracked from the newest window
// keyframe that observed it (at the window's refined position); when it measures a pose consistent with
// the prediction, tracking resumes on it and the rebuilt map is dropped, so the error the
// prediction made while lost is undone; otherwise it stays in the estimate.
//
// What it publishes besides the pose (the estimator owns their meaning):
//   reset_counter   increments when a map is initialized (the first after reset(), or after
//                   one) and at every relocalization (a discontinuous correction): whatever a
//                   consumer built on the estimate before it is to be dropped
//   covariance      pose_covariance (pose_covariance.hpp layout, the left camera): the anchor's
//                   plus this frame's PnP measurement covariance. The anchor is the back end's
//                   marginal of its newest keyframe relative to the window's gauge (the fixed
//                   oldest keyframe; with ba.marginalize the epoch's first, whose knowledge the
//                   prior carries) plus the covariance published for the gauge keyframe, or,
//                   without a back end, the pose covariance of the keyframe that last
//                   triangulated points (so it grows like the drift, keyframe to keyframe).
//                   A lost frame grows the last measured covariance by lost_*_sigma_* (1
//                   sigma per second); initializing frames and the one that starts
//                   the map (the reset pose, not an estimate) carry kUnknownVariance.
//   landmarks       on keyframes: the live map points (refined by the back end when there is
//                   one) with their tracked-frame count, stereo depth sigma (0.5 px disparity)
//                   and RMS reprojection error over the frames that measured them; then, in
//                   id order, the back end's window's other landmarks (tracks since lost that
//                   a keyframe in the window still observes) at the window's refined position,
//                   with the statistics they had when last tracked at a keyframe; the window's
//                   set holds at most window_landmark_capacity() (results not coming back:
//                   the oldest held landmarks are dropped first)
//
// Camera frame: OpenCV optical frame (x right, y down, z forward); the right camera is
// baseline_m along +x of the left one; pixel centres at integer coordinates.
// Allocation: buffers are sized at create() and reused; after warm-up project code on the
// calling (front-end) thread allocates nothing per frame when the back end is threaded and
// the caller reuses its VoFrame (process with an output frame); OpenCV's calls allocate (they
// are marked for a LibraryCallProbe, tests/vio_allocation_test.cpp lists them). The inline
// back end (Ceres) allocates on this thread. Bad input (empty or mismatched images,
// non-finite or decreasing time, process before reset) is an error value, never a crash.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "apace/core/error.hpp"
#include "apace/vio/async_back_end.hpp"
#include "apace/vio/back_end_job.hpp"
#include "apace/vio/gyro_integrator.hpp"
#include "apace/vio/imu_sample_buffer.hpp"
#include "apace/vio/library_call_probe.hpp"
#include "apace/vio/motion_prior.hpp"
#include "apace/vio/pose_covariance.hpp"
#include "apace/vio/sliding_window_ba.hpp"

namespace apace {

struct StereoVoConfig {
  int width_px = 640;
  int height_px = 480;
  double fx = 343.2, fy = 442.1, cx = 319.5, cy = 239.5;
  double baseline_m = 0.05;

  int max_features = 250;          // live tracks at most
  int min_distance_px = 12;        // spacing of detected corners
  double min_eigenvalue = 5.0e-3;  // absolute corner strength (cornerMinEigenVal, 5x5 block, 3x3 Sobel)
  int klt_window_px = 21;
  int klt_levels = 3;
  double max_fb_error_px = 0.7;    // forward-backward check, tracking and stereo
  double max_stereo_dv_px = 1.0;   // rectified pair: same row
  double min_depth_m = 0.2;
  double max_depth_m = 8.0;
  double ransac_reprojection_px = 1.5;
  int ransac_iterations = 100;
  int min_inliers = 15;            // fewer: the frame is lost
  int keyframe_min_matched = 100;  // fewer: detect and triangulate new points
  double max_step_m = 1.0;         // pose step between measured frames above this: lost
  bool motion_prior = true;        // false: the frame-to-map VO without a motion model
  MotionPriorConfig prior;
  bool bundle_adjustment = true;   // false: no back end
  int ba_keyframe_interval = 4;    // a measured frame this many frames after the last keyframe is one
  // Flight: the back end on its own thread, posted to and never waited for (a keyframe that
  // finds it busy is dropped); its result is applied at the frame that finds it ready.
  // false: inline after each keyframe's output, applied from the next frame (lock-step and
  // evaluation: the same bits on every machine).
  bool ba_threaded = false;
  // With ba_threaded: the back end's thread is the host's (back_end_worker(), a node runner's)
  // instead of one of its own.
  bool ba_host_thread = false;
  // After a loss, relocalize against the map from before it (the last measured frame's and
  // the window's landmarks) for this long after the last measured frame (0: never;
  // needs motion_prior) before settling on the map rebuilt at the prediction.
  double relocalize_s = 0.5;
  // Relocalize against the back end's window keyframes too, not only the last measured frame
  // (up to window_keyframes more KLT passes per frame while recovering).
  bool relocalize_window = true;
  // While lost, the published pose's 1-sigma grows by these per second (per axis) from the
  // last measured covariance: a prediction's error from an unmodelled acceleration of about
  // 2 m/s^2 over half a second.
  double lost_position_sigma_mps = 0.5;
  double lost_rotation_sigma_dps = 10.0;
  // The left camera's orientation in the frame of the gyroscope samples given to add_gyro()
  // (the body's): with them the prediction turns by the measured rotation between frames.
  Eigen::Matrix3d R_body_cam = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_body_cam_m = Eigen::Vector3d::Zero();  // the left camera's centre in the body frame
  // Fuse the IMU (add_imu) in the back end: each keyframe carries the preintegration since the
  // last keyframe given to the back end (ba.imu; its extrinsics are taken from R_body_cam and
  // p_body_cam_m). Needs bundle_adjustment. false: the samples only turn the prediction.
  bool imu = false;
  BaConfig ba;

  Status validate() const;
};

struct VoTrack {
  std::int64_t id = 0;           // stable over the track's life
  Eigen::Vector2f uv = Eigen::Vector2f::Zero();  // pixel in the left image of this frame
  Eigen::Vector3f point_world = Eigen::Vector3f::Zero();  // its map point
  bool inlier = false;           // PnP inlier in this frame
  bool created = false;          // triangulated in this frame
};

struct VoLandmark {
  std::int64_t id = 0;           // its track's id
  Eigen::Vector3d position_world = Eigen::Vector3d::Zero();
  double depth_sigma_m = 0.0;    // 1 sigma along the ray at its triangulation (0.5 px disparity)
  double reprojection_px = 0.0;  // RMS over the frames that measured it (0 until one did)
  int observations = 0;          // frames it was tracked in, its triangulation included
};

struct VoFrame {
  double t_s = 0.0;
  bool initializing = false;     // no map yet: the pose is the reset pose, not an estimate
  bool lost = false;
  bool keyframe = false;         // new map points were added in this frame
  bool rejected_jump = false;    // the measured pose left the prior's gate (then lost)
  bool relocalized = false;      // measured against the map from before a loss (tracking resumed)
  bool gyro_predicted = false;   // the prediction turned by the gyroscope's rotation since the last frame
  Eigen::Isometry3d T_world_cam = Eigen::Isometry3d::Identity();
  int tracked = 0;               // map points tracked into this frame
  int matched = 0;               // PnP inliers (0 when lost)
  int triangulated = 0;          // map points created in this frame
  BaSummary ba;                  // the back end's solve after this frame (keyframes = 0: none)
  bool ba_applied = false;       // a result moved the map and the pose (inline: from the next frame on)
  bool ba_posted = false;        // threaded: this keyframe was handed to the back end (false: it was busy)
  bool ba_rejected = false;      // a result moved its keyframe beyond the prior's frame gate: not applied, window emptied
  double front_end_s = 0.0;      // wall time of this frame's tracking, pose and triangulation
  double back_end_s = 0.0;       // wall time of the back end's solve after it (0 without one)
  std::uint32_t reset_counter = 0;  // see the header comment
  PoseCovariance pose_covariance = PoseCovariance::Zero();  // the left camera's, see the header comment
  bool has_measurement_covariance = false;
  PoseCovariance measurement_covariance = PoseCovariance::Zero();  // this frame's PnP alone
  bool landmarks_updated = false;  // a keyframe: `landmarks` is the current set
  std::vector<VoLandmark> landmarks;
  std::vector<VoTrack> tracks;   // live tracks after this frame
};

class StereoVo {
 public:
  static constexpr double kUnknownVariance = 1.0e6;  // initializing: not an estimate
  static constexpr double kDisparitySigmaPx = 0.5;   // of a stereo match (landmark depth sigma)
  static constexpr double kMinPixelSigmaPx = 0.3;    // floor of the PnP residual sigma
  static Result<StereoVo> create(const StereoVoConfig& config);

  // Starts (or restarts) at a known left-camera pose; initializing until a frame can build the
  // first map.
  Status reset(const Eigen::Isometry3d& T_world_cam);

  // One rectified stereo pair (CV_8UC1, the configured size), time strictly increasing.
  Result<VoFrame> process(const cv::Mat& left, const cv::Mat& right, double t_s);
  // The same into *out, whose vectors' capacity is reused (no allocation once they have grown).
  Status process(const cv::Mat& left, const cv::Mat& right, double t_s, VoFrame* out);
  // A gyroscope sample (the body's rate, R_body_cam's frame; time on the frames' clock,
  // increasing). Samples reaching past the next frame's time let its prediction turn by the
  // measured rotation. Errors: non-finite values, time not increasing.
  Status add_gyro(double t_s, const Eigen::Vector3d& rate_body_radps) { return gyro_.add(t_s, rate_body_radps); }
  // An IMU sample (specific force and rate, body frame): the gyroscope's part as add_gyro(),
  // and with `imu` kept for the back end's preintegration. Errors as add_gyro's.
  Status add_imu(double t_s, const Eigen::Vector3d& accel_body_mps2, const Eigen::Vector3d& rate_body_radps);
  // The back end's latest estimate of the IMU's biases (zero until one came back).
  const ImuBias& imu_bias() const noexcept { return imu_bias_; }

  const StereoVoConfig& config() const noexcept { return config_; }
  // Marks each OpenCV call for the probe (nullptr: none); the probe outlives its use here.
  void set_library_probe(LibraryCallProbe* probe) noexcept { probe_ = probe; }
  // ba_host_thread: the back end the host's thread serves (stopped and joined before this
  // goes); nullptr otherwise.
  Worker* back_end_worker() noexcept { return config_.ba_host_thread ? async_.get() : nullptr; }

 private:
  struct MapPoint {
    std::int64_t id;
    cv::Point2f uv;
    cv::Point3f world;
    bool created;
    float u_right;  // right-image column where the point was created (this frame only)
    float depth_sigma_m = 0.0f;
    int seen = 1;            // frames tracked in, the creating one included
    int measured = 0;        // frames whose pose it was an inlier of
    float sq_error_px2 = 0;  // sum of its squared reprojection errors over those frames
  };
  using RefinedLandmarks = std::vector<std::pair<std::int64_t, Eigen::Vector3d>>;  // sorted by id
  // A keyframe given to the back end: its image and the points it observed there, kept at
  // the window's positions (apply()), to relocalize against after a loss.
  struct KeyframeView {
    std::vector<cv::Mat> pyramid;
    std::vector<MapPoint> points;
  };
  // The window's keyframe views, oldest first, in slots reused (their buffers kept).
  class ViewRing {
   public:
    void reserve(std::size_t capacity, std::size_t points, std::size_t levels);
    std::size_t size() const noexcept { return size_; }
    KeyframeView& at(std::size_t i) noexcept { return slots_[(head_ + i) % slots_.size()]; }
    const KeyframeView& at(std::size_t i) const noexcept { return slots_[(head_ + i) % slots_.size()]; }
    void push(const std::vector<cv::Mat>& pyramid, const std::vector<MapPoint>& points);
    void clear() noexcept;

   private:
    std::vector<KeyframeView> slots_;
    std::size_t head_ = 0, size_ = 0;
  };
  struct Snapshot {
    std::vector<MapPoint> points;
    std::vector<cv::Mat> pyramid;
    double t_s = -1.0;
    PoseCovariance anchor = PoseCovariance::Zero();
    ViewRing window;  // the window's keyframes at the loss
  };
  struct Candidate {
    float v;
    int x, y;
  };
  // Per-frame working buffers, sized at create() (they only grow past that on a larger input).
  struct Scratch {
    std::vector<cv::Point2f> p0, p1, pb, guesses;          // track()
    std::vector<cv::Point2f> right, back;                  // right_columns()
    std::vector<unsigned char> st1, st2;
    std::vector<float> err;
    std::vector<cv::Point2f> corners, keyframe_pixels;     // add_points(), make_job()
    std::vector<float> right_columns;
    std::vector<unsigned char> occupied;
    std::vector<Candidate> candidates;
    std::vector<cv::Point3f> world, inlier_world;          // measure()
    std::vector<cv::Point2f> pixels, inlier_pixels;
    std::vector<cv::Point2f> projected;                    // the PnP covariance's projectPoints
    cv::Mat jacobian;                                      // its storage: rows for every candidate
    std::vector<int> inliers, relocalization_inliers;
    std::vector<MapPoint> tracked, relocalization, unseen;  // swapped with points_
    std::vector<std::int64_t> ids;
    std::vector<cv::Mat> pyramid;                          // this frame's (swapped with prev_pyramid_)
    cv::Mat eigenvalues, dilated, rvec, tvec, K;
  };
  StereoVo() = default;
  void size_buffers();
  int add_points(const cv::Mat& left, const cv::Mat& right, int max_new);
  // The candidates for new points, strongest first, away from live tracks (scratch_.pixels).
  void corner_candidates(const cv::Mat& left, int max_new);
  void relocalization_points(const std::vector<cv::Mat>& pyramid, const Eigen::Isometry3d& predicted, std::vector<MapPoint>* found);
  static void follow_correction(const Eigen::Isometry3d& delta, const RefinedLandmarks& refined, MapPoint* p);
  void move_views(const Eigen::Isometry3d& delta, const RefinedLandmarks& refined);
  // Where the backward pass of the forward-backward check starts: at the forward result (a
  // frame to the next), or displaced from the start as the forward result is from the
  // prediction (relocalizing: a displacement far beyond the pyramid's reach).
  enum class BackwardStart { kForwardResult, kMirroredPrediction };
  // Appends the points that track from -> to to *kept.
  void track(const std::vector<MapPoint>& points, const std::vector<cv::Mat>& from, const std::vector<cv::Mat>& to,
             const Eigen::Isometry3d& predicted, std::vector<MapPoint>* kept,
             BackwardStart backward = BackwardStart::kForwardResult);
  // The measured pose and its inliers' indices into points, or false.
  bool measure(const std::vector<MapPoint>& points, const Eigen::Isometry3d& start, Eigen::Isometry3d* T,
               std::vector<int>* inliers, std::optional<PoseCovariance>* covariance = nullptr);
  void to_rvec_tvec(const Eigen::Isometry3d& T_wc);
  Eigen::Isometry3d from_rvec_tvec();
  void score_inliers(const Eigen::Isometry3d& T);
  void keep_inliers(const std::vector<int>& inliers);
  bool predict_rotation(double t_s);
  void fill_covariance(double t_s, VoFrame* out);
  void fill_landmarks(VoFrame* out);
  void fill_tracks(VoFrame* out) const;
  bool relocalize(const std::vector<cv::Mat>& pyramid, const Eigen::Isometry3d& predicted, double t_s,
                  Eigen::Isometry3d* T, std::vector<int>* inliers);
  // The right image's column of each left pixel into *out, NaN where the match fails.
  void right_columns(const cv::Mat& left, const cv::Mat& right, const std::vector<cv::Point2f>& pl, std::vector<float>* out);
  void make_job(const cv::Mat& left, const cv::Mat& right, double t_s);
  void keep_imu_since(double t_s);
  bool apply(const BackEndResult& r, bool cull, VoFrame* out);
  void keep_window_landmarks(const RefinedLandmarks& refined);
  bool drop_oldest_held_landmark(const std::vector<std::int64_t>& live);
  void clear_back_end();
  PoseCovariance gauge_covariance(std::int64_t keyframe_id) const;
  void run_back_end(const cv::Mat& left, const cv::Mat& right, const std::vector<cv::Mat>& pyramid, VoFrame* out);
  void track_and_measure(const cv::Mat& left, const cv::Mat& right, const std::vector<cv::Mat>& pyramid, double t_s, VoFrame* out);
  void initialize(const cv::Mat& left, const cv::Mat& right, double t_s, VoFrame* out);
  Status check_input(const cv::Mat& left, const cv::Mat& right, double t_s) const;
  void start_frame(double t_s, VoFrame* out, bool reserve) const;
  Status run_frame(const cv::Mat& left, const cv::Mat& right, double t_s, VoFrame* out, bool reuse);
  // The window's landmarks kept at most (two windows' and the live ones; beyond, the oldest
  // held ones are dropped first).
  std::size_t window_landmark_capacity() const noexcept {
    return (2 * static_cast<std::size_t>(config_.ba.window_keyframes) + 2) * static_cast<std::size_t>(config_.max_features);
  }
  void remember_last_good(const std::vector<cv::Mat>& pyramid, double t_s);
  void take_snapshot();
  void drop_snapshot();

  StereoVoConfig config_;
  LibraryCallProbe* probe_ = nullptr;
  Scratch scratch_;
  BackEndJob job_;                          // the keyframe's job, its buffers reused
  bool has_pose_ = false;
  bool first_ = true;
  double last_t_ = 0.0;
  bool has_last_t_ = false;
  Eigen::Isometry3d pose_ = Eigen::Isometry3d::Identity();
  MotionPrior prior_;
  GyroIntegrator gyro_;
  ImuSampleBuffer imu_;
  ImuBias imu_bias_;
  struct BackEndKeyframe {
    std::int64_t id = -1;
    double t_s = 0.0;
    std::uint64_t epoch = 0;
  };
  BackEndKeyframe last_posted_;             // the last keyframe given to the back end
  std::optional<SlidingWindowBa> ba_;       // inline back end
  std::unique_ptr<AsyncBackEnd> async_;     // threaded back end
  std::uint64_t epoch_ = 0;                 // map epoch: a loss or reset starts a new one
  Snapshot last_good_;                      // the last measured frame (while not recovering)
  Snapshot snapshot_;                       // recovering from a loss: what to relocalize against
  bool recovering_ = false;                 // snapshot_ holds a map from before a loss
  std::int64_t frame_index_ = 0;
  std::int64_t last_keyframe_ = 0;
  std::vector<MapPoint> points_;
  std::vector<cv::Mat> prev_pyramid_;
  std::int64_t next_id_ = 0;
  std::uint32_t reset_counter_ = 0;
  std::int64_t init_frame_ = -1;  // the frame that started the map
  std::optional<PoseCovariance> measurement_cov_;  // this frame's (cleared per frame)
  PoseCovariance anchor_cov_ = PoseCovariance::Zero();      // see the header comment
  PoseCovariance last_measured_cov_ = PoseCovariance::Zero();
  double last_measured_t_ = 0.0;
  std::vector<VoLandmark> window_landmarks_;  // the back end's, as last published or refined; sorted by id, bounded (see above)
  ViewRing views_;                            // the window's keyframes (at most window_keyframes)
  std::vector<std::pair<std::int64_t, PoseCovariance>> posted_;  // keyframes in the back end's epoch, their covariance
  PoseCovariance epoch_first_cov_ = PoseCovariance::Zero();
};

}  // namespace apace

// apace-vio: odometry on rt/apace/vio/odometry, tracked features on rt/apace/vio/features and,
// after each keyframe of the visual odometry, its landmarks on rt/apace/vio/landmarks, from
// the source vio.source names:
//   simulated     SimulatedOdometrySource (perfect tracking of the last setpoint + noise) at
//                 vio.rate_hz, features empty; a warning at start says so
//   camera_topic, directory, v4l2
//                 VisualOdometrySource: stereo pairs from that source, modules/vio StereoVo,
//                 one odometry and one features sample per processed pair; the loop looks
//                 at the frame source at vio.rate_hz and, on camera_topic, also the moment
//                 a pair arrives (ClockedLoop::wake_on)
// A V4L2 camera that goes away is reopened every second; meanwhile the odometry says lost.
// With vio.gyro, the body rates of rt/apace/imu (every batch, before each pair) turn the
// visual odometry's prediction. The map frame is the scenario's: the estimate starts from
// its start pose.
#include <optional>

#include <opencv2/core/utility.hpp>

#include "apace/rt/node_runner.hpp"
#include "apace/rt/odometry_source.hpp"
#include "apace/rt/processes.hpp"
#include "apace/rt/visual_odometry_source.hpp"
#include "apace/scenario/scenario.hpp"

namespace apace::rt {

namespace {
constexpr std::string_view kName = "apace-vio";

Result<std::unique_ptr<StereoFrameSource>> make_frame_source(const ProcessConfig& cfg, const Participant& pp,
                                                             const StereoCalibration& cal) {
  if (cfg.vio.source == "camera_topic") return make_camera_topic_source(pp, cal.width_px, cal.height_px);
  if (cfg.vio.source == "directory") return make_directory_source(cfg.vio.directory, cal.width_px, cal.height_px);
  return make_v4l2_source(cfg.vio.device, cal.width_px, cal.height_px);
}

StereoVoConfig vo_config_of(const ProcessConfig& cfg) {
  StereoVoConfig c;
  c.motion_prior = cfg.vio.estimator != "frame_to_map";
  c.bundle_adjustment = cfg.vio.estimator == "window";
  c.ba.window_keyframes = cfg.vio.window.keyframes;
  c.ba.max_iterations = cfg.vio.window.max_iterations;
  c.ba.marginalize = cfg.vio.window.marginalize;
  c.ba_keyframe_interval = cfg.vio.window.keyframe_interval;
  c.relocalize_s = cfg.vio.relocalization.max_s;
  c.relocalize_window = cfg.vio.relocalization.window_landmarks;
  // In flight the front end never waits for the optimizer; under lock-step the back end
  // runs inline with its fixed one-frame lag, so replays stay bit-identical.
  c.ba_threaded = cfg.clock.source != "lockstep";
  c.ba_host_thread = c.ba_threaded;  // the runner's worker thread "back_end"
  c.imu = cfg.vio.imu == "on";
  return c;
}

class VioNode final : public Node {
 public:
  explicit VioNode(LibraryCallProbe* library_probe) noexcept : library_probe_(library_probe) {}

  StartStatus configure(NodeContext& ctx) override {
    const ProcessConfig& cfg = ctx.config();
    cfg_ = &cfg;
    auto scenario = load_scenario(cfg.scenario);
    if (!scenario) return bad_config(scenario.error().message);
    if (auto s = open_topics(ctx); !s) return s;
    const double start[3] = {scenario->start_position_m.x(), scenario->start_position_m.y(),
                             scenario->start_position_m.z()};
    simulated_.emplace(start, scenario->start_yaw_rad, cfg.vio.position_noise_m, cfg.vio.velocity_noise_mps,
                       cfg.vio.seed);
    if (cfg.vio.source == "simulated") {
      log_line(kName, "warn",
               "odometry source: SIMULATED (perfect tracking of the last setpoint + noise), not visual odometry");
    } else if (auto s = open_visual(ctx, *scenario); !s) {
      return s;
    }
    // Lockstep: the simulated source, or camera_topic frames (the loop waits on the camera
    // reader); a directory or a V4L2 camera keeps its own time.
    if (cfg.clock.source == "lockstep" && visual_ && visual_->frame_source().camera_reader() == nullptr)
      return bad_config("clock.source lockstep: vio.source must be simulated or camera_topic (not " + cfg.vio.source +
                        ")");
    ctx.set_period_ns(static_cast<std::int64_t>(1e9 / cfg.vio.rate_hz));
    return {};
  }

  Status bind(ClockedLoop& loop) override {
    loop.report_output(msg::ClockTopic::kOdometry, [this] { return odom_.header.seq; });
    if (!visual_) return loop.gate_input(msg::ClockTopic::kSetpoint, sp_->reader());
    const Reader<msg::CameraFrames>* camera = visual_->frame_source().camera_reader();
    if (camera == nullptr) return {};
    if (auto g = loop.gate_input(msg::ClockTopic::kCameraFrames, *camera); !g) return g;
    if (cfg_->vio.gyro)  // the batches due before a step are fed before its pair, whatever DDS's timing
      if (auto g = loop.gate_input(msg::ClockTopic::kImu, imu_->reader()); !g) return g;
    return loop.wake_on(*camera);
  }

  StepResult step(std::uint64_t now_ns) noexcept override {
    if (!visual_ && sp_->update()) simulated_->track(sp_->get());
    if (visual_ && cfg_->vio.gyro) feed_gyro(now_ns);
    OdometrySource& odometry = visual_ ? static_cast<OdometrySource&>(*visual_) : *simulated_;
    if (odometry.estimate(now_ns, odom_)) publish_estimate();
    if (!visual_) {
      if (++tick_ % 5 == 0) publish_empty_features(now_ns);
      return StepResult::kContinue;
    }
    watch_camera();
    return visual_->error() || visual_->finished() ? StepResult::kStop : StepResult::kContinue;
  }

  std::uint64_t dropped_messages() const noexcept override {
    return sp_->counters().rejected() + (visual_ ? visual_->rejected_frames() : 0);
  }
  WriteCounters main_writes() const noexcept override { return odom_pub_->counters(); }

  int finish() override {
    if (visual_ && visual_->error()) {
      log_line(kName, "error", visual_->error()->message);
      return 1;
    }
    if (visual_ && visual_->finished()) log_line(kName, "info", "frame source finished: end of the recorded sequence");
    return 0;
  }

  void summarize(std::ostream& json) const override {
    json << "\"odometry_source\":\"" << cfg_->vio.source << "\",\"setpoints_received\":" << sp_->counters().accepted
         << ",\"dropped\":" << sp_->counters().rejected() << ",\"writes\":{\"loaned\":" << odom_pub_->counters().loaned
         << ",\"copied\":" << odom_pub_->counters().copied << "}";
    if (!visual_) return;
    const auto& device = visual_->frame_source().device_counters();
    json << ",\"frames\":" << visual_->frames() << ",\"lost_frames\":" << visual_->lost_frames()
         << ",\"rejected_frames\":" << visual_->rejected_frames() << ",\"landmark_sets\":" << lm_snapshot_
         << ",\"imu_batches\":" << imu_->counters().accepted << ",\"imu_rejected\":" << imu_->counters().rejected()
         << ",\"gyro_samples\":" << visual_->gyro_samples() << ",\"gyro_rejected\":" << visual_->gyro_rejected()
         << ",\"camera_read_errors\":" << device.read_errors << ",\"camera_losses\":" << device.device_losses
         << ",\"camera_reopens\":" << device.reopens;
  }

 private:
  StartStatus open_topics(NodeContext& ctx) {
    auto sp = ctx.subscribe<msg::Setpoint>();
    auto imu = ctx.subscribe<msg::Imu>();
    auto odom = ctx.advertise<msg::Odometry>();
    auto feat = ctx.advertise<msg::Features>();
    auto lm = ctx.advertise<msg::Landmarks>();
    if (auto s = first_error(sp, imu, odom, feat, lm); !s) return cannot_start(s.error().message);
    sp_.emplace(std::move(*sp)), imu_.emplace(std::move(*imu));
    odom_pub_.emplace(std::move(*odom)), feat_pub_.emplace(std::move(*feat)), lm_pub_.emplace(std::move(*lm));
    return {};
  }

  StartStatus open_visual(NodeContext& ctx, const Scenario& scenario) {
    const ProcessConfig& cfg = ctx.config();
    auto cal = load_stereo_calibration(cfg.vio.calibration);
    if (!cal) return bad_config(cal.error().message);
    auto frames = make_frame_source(cfg, ctx.participant(), *cal);
    if (!frames) return cannot_start(frames.error().message);
    Eigen::Isometry3d T_wb = Eigen::Isometry3d::Identity();
    T_wb.linear() = Eigen::AngleAxisd(scenario.start_yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T_wb.translation() = scenario.start_position_m;
    cv::setNumThreads(cfg.vio.opencv_threads > 0 ? cfg.vio.opencv_threads : -1);  // -1: OpenCV's default pool
    auto vo = VisualOdometrySource::create(std::move(*frames), *cal, T_wb, vo_config_of(cfg));
    if (!vo) return bad_config(vo.error().message);
    visual_ = std::move(*vo);
    if (library_probe_) visual_->set_library_probe(library_probe_);
    if (Worker* back_end = visual_->back_end_worker()) ctx.add_worker("back_end", *back_end);
    log_line(kName, "info", "odometry source: visual odometry (StereoVo, estimator " + cfg.vio.estimator + ") on " +
                                cfg.vio.source + " frames, calibration " + cfg.vio.calibration + ", start pose of " +
                                cfg.scenario);
    return {};
  }

  // Every waiting IMU batch, oldest first, into the estimator (bounded: a reliable depth-4 history).
  void feed_gyro(std::uint64_t now_ns) noexcept {
    ReceiveCounters& rx = imu_->counters();
    for (int i = 0; i < 16; ++i) {
      auto r = imu_->reader().take_visit([&](const msg::Imu& m) {
        const Rejection why = check(m);
        if (why != Rejection::kNone) {
          ++(why == Rejection::kVersion ? rx.rejected_version : rx.rejected_invalid);
          return;
        }
        ++rx.accepted;
        for (std::uint32_t k = 0; k < m.count; ++k)
          visual_->add_imu(m.samples[k].stamp_ns, m.samples[k].linear_acceleration_mps2,
                           m.samples[k].angular_velocity_radps, now_ns);
      });
      if (!r) imu_->count_dds_error();
      if (!r || *r == 0) return;
    }
  }

  void publish_estimate() noexcept {
    odom_pub_->publish([&](msg::Odometry& out) noexcept { out = odom_; });
    if (!visual_) return;
    feat_pub_->publish([&](msg::Features& f) noexcept { visual_->features(++feat_seq_, f); });
    const std::uint16_t batches = visual_->landmark_batches();
    if (batches > 0) ++lm_snapshot_;
    for (std::uint16_t b = 0; b < batches; ++b)
      lm_pub_->publish([&](msg::Landmarks& m) noexcept { visual_->landmarks(++lm_seq_, lm_snapshot_, b, m); });
  }

  // The simulated source tracks nothing: empty features at a fifth of the rate.
  void publish_empty_features(std::uint64_t now_ns) noexcept {
    feat_pub_->publish([&](msg::Features& f) noexcept {
      stamp(f.header, msg::kFrameCameraLeft, ++feat_seq_, now_ns);
      f.image_stamp_ns = now_ns;
      f.count = 0;
    });
  }

  void watch_camera() noexcept {
    if (visual_->frame_source().device_lost() == camera_down_) return;
    camera_down_ = !camera_down_;  // rare: a log line is affordable
    LogLine(kName, camera_down_ ? LogLevel::kError : LogLevel::kInfo)
        << "camera " << cfg_->vio.device
        << (camera_down_ ? " went away: odometry says lost until it is back (reopened every 1 s)" : " is back");
  }

  LibraryCallProbe* library_probe_;
  const ProcessConfig* cfg_ = nullptr;
  std::optional<Subscription<msg::Setpoint>> sp_;
  std::optional<Subscription<msg::Imu>> imu_;
  std::optional<Publication<msg::Odometry>> odom_pub_;
  std::optional<Publication<msg::Features>> feat_pub_;
  std::optional<Publication<msg::Landmarks>> lm_pub_;
  std::optional<SimulatedOdometrySource> simulated_;
  std::unique_ptr<VisualOdometrySource> visual_;
  msg::Odometry odom_{};
  std::uint64_t feat_seq_ = 0, lm_seq_ = 0, tick_ = 0;
  std::uint32_t lm_snapshot_ = 0;
  bool camera_down_ = false;
};
}  // namespace

std::unique_ptr<Node> make_vio_node(LibraryCallProbe* library_probe) {
  return std::make_unique<VioNode>(library_probe);
}

int run_vio(const CommonOptions& options) {
  return run_node(kName, options, [] { return make_vio_node(); });
}

}  // namespace apace::rt

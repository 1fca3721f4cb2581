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
#include <sstream>

#include <opencv2/core/utility.hpp>

#include "apace/rt/odometry_source.hpp"
#include "apace/rt/processes.hpp"
#include "apace/rt/visual_odometry_source.hpp"
#include "apace/scenario/scenario.hpp"

namespace apace::rt {

namespace {
Result<std::unique_ptr<StereoFrameSource>> make_frame_source(const ProcessConfig& cfg, const Participant& pp,
                                                             const StereoCalibration& cal) {
  if (cfg.vio.source == "camera_topic") return make_camera_topic_source(pp, cal.width_px, cal.height_px);
  if (cfg.vio.source == "directory") return make_directory_source(cfg.vio.directory, cal.width_px, cal.height_px);
  return make_v4l2_source(cfg.vio.device, cal.width_px, cal.height_px);
}

// Every waiting IMU batch, oldest first, into the estimator (bounded: a reliable depth-4 history).
void feed_gyro(Reader<msg::Imu>& reader, VisualOdometrySource& visual, ReceiveCounters& rx, std::uint64_t& dds_errors,
               std::uint64_t now_ns) noexcept {
  for (int i = 0; i < 16; ++i) {
    auto r = reader.take_visit([&](const msg::Imu& m) {
      const Rejection why = check(m);
      if (why != Rejection::kNone) {
        ++(why == Rejection::kVersion ? rx.rejected_version : rx.rejected_invalid);
        return;
      }
      ++rx.accepted;
      for (std::uint32_t k = 0; k < m.count; ++k) visual.add_imu(m.samples[k].stamp_ns, m.samples[k].linear_acceleration_mps2, m.samples[k].angular_velocity_radps, now_ns);
    });
    if (!r) ++dds_errors;
    if (!r || *r == 0) return;
  }
}
}  // namespace

int run_vio(const CommonOptions& options) {
  constexpr std::string_view kName = "apace-vio";
  const LogDrain log_drain;  // log lines leave from its thread (rt_log.hpp)
  // First: a SIGTERM during a long start-up (world build, renderer) ends the process cleanly.
  const auto& stop = install_stop_signals();
  auto cfg = load_with_overrides(options);
  if (log_failure(kName, cfg)) return 2;
  auto scenario = load_scenario(cfg->scenario);
  if (log_failure(kName, scenario)) return 2;
  const bool simulated = cfg->vio.source == "simulated";
  StereoCalibration calibration;
  if (!simulated) {
    auto cal = load_stereo_calibration(cfg->vio.calibration);
    if (log_failure(kName, cal)) return 2;
    calibration = *cal;
  }
  auto transport = open_transport(kName, *cfg);
  if (log_failure(kName, transport)) return 1;
  const Participant& pp = transport->participant;
  auto sp_topic = Topic<msg::Setpoint>::create(pp);
  auto odom_topic = Topic<msg::Odometry>::create(pp);
  auto feat_topic = Topic<msg::Features>::create(pp);
  auto status_topic = Topic<msg::LoopStatus>::create(pp);
  auto lm_topic = Topic<msg::Landmarks>::create(pp);
  auto imu_topic = Topic<msg::Imu>::create(pp);
  if (log_failure(kName, first_error(sp_topic, odom_topic, feat_topic, status_topic, lm_topic, imu_topic))) return 1;
  auto sp_reader = Reader<msg::Setpoint>::create(pp, *sp_topic);
  auto odom_writer = Writer<msg::Odometry>::create(pp, *odom_topic);
  auto feat_writer = Writer<msg::Features>::create(pp, *feat_topic);
  auto status_writer = Writer<msg::LoopStatus>::create(pp, *status_topic);
  auto lm_writer = Writer<msg::Landmarks>::create(pp, *lm_topic);
  auto imu_reader = Reader<msg::Imu>::create(pp, *imu_topic);
  if (log_failure(kName, first_error(sp_reader, odom_writer, feat_writer, status_writer, lm_writer, imu_reader))) return 1;

  const double start[3] = {scenario->start_position_m.x(), scenario->start_position_m.y(),
                           scenario->start_position_m.z()};
  SimulatedOdometrySource simulated_source(start, scenario->start_yaw_rad, cfg->vio.position_noise_m,
                                           cfg->vio.velocity_noise_mps, cfg->vio.seed);
  std::unique_ptr<VisualOdometrySource> visual;
  if (simulated) {
    log_line(kName, "warn", "odometry source: SIMULATED (perfect tracking of the last setpoint + noise), not visual odometry");
  } else {
    auto frames = make_frame_source(*cfg, pp, calibration);
    if (log_failure(kName, frames)) return 1;
    Eigen::Isometry3d T_wb = Eigen::Isometry3d::Identity();
    T_wb.linear() = Eigen::AngleAxisd(scenario->start_yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T_wb.translation() = scenario->start_position_m;
    cv::setNumThreads(cfg->vio.opencv_threads > 0 ? cfg->vio.opencv_threads : -1);  // -1: OpenCV's default pool
    StereoVoConfig vo_config;
    vo_config.motion_prior = cfg->vio.estimator != "frame_to_map";
    vo_config.bundle_adjustment = cfg->vio.estimator == "window";
    vo_config.ba.window_keyframes = cfg->vio.window.keyframes;
    vo_config.ba.max_iterations = cfg->vio.window.max_iterations;
    vo_config.ba.marginalize = cfg->vio.window.marginalize;
    vo_config.ba_keyframe_interval = cfg->vio.window.keyframe_interval;
    vo_config.relocalize_s = cfg->vio.relocalization.max_s;
    vo_config.relocalize_window = cfg->vio.relocalization.window_landmarks;
    // In flight the front end never waits for the optimizer; under lock-step the back end
    // runs inline with its fixed one-frame lag, so replays stay bit-identical.
    vo_config.ba_threaded = cfg->clock.source != "lockstep";
    vo_config.imu = cfg->vio.imu == "on";
    auto vo = VisualOdometrySource::create(std::move(*frames), calibration, T_wb, vo_config);
    if (log_failure(kName, vo)) return 2;
    visual = std::move(*vo);
    log_line(kName, "info", "odometry source: visual odometry (StereoVo, estimator " + cfg->vio.estimator + ") on " +
                                cfg->vio.source + " frames, calibration " +
                                cfg->vio.calibration + ", start pose of " + cfg->scenario);
  }
  OdometrySource& odometry = simulated ? static_cast<OdometrySource&>(simulated_source) : *visual;
  msg::Setpoint sp{};
  msg::Odometry odom{};
  msg::LoopStatus status{};
  ReceiveCounters sp_rx, imu_rx;
  std::uint64_t dds_errors = 0, status_seq = 0, feat_seq = 0, lm_seq = 0, tick = 0;
  std::uint32_t lm_snapshot = 0;
  int exit_code = 0;
  bool camera_down = false;

  // Lockstep: the simulated source, or camera_topic frames (the loop waits on the camera
  // reader); a directory or a V4L2 camera keeps its own time.
  const Reader<msg::CameraFrames>* camera_reader = visual ? visual->frame_source().camera_reader() : nullptr;
  if (cfg->clock.source == "lockstep" && !simulated && camera_reader == nullptr) {
    log_line(kName, "error", "clock.source lockstep: vio.source must be simulated or camera_topic (not " + cfg->vio.source + ")");
    return 2;
  }
  auto loop_r = ClockedLoop::create(pp, kName, static_cast<std::int64_t>(1e9 / cfg->vio.rate_hz), cfg->clock, stop);
  if (log_failure(kName, loop_r)) return 1;
  ClockedLoop& loop = *loop_r;
  if (simulated) {
    if (auto g = loop.gate_input(msg::ClockTopic::kSetpoint, *sp_reader); log_failure(kName, g)) return 1;
  } else if (camera_reader != nullptr) {
    if (auto g = loop.gate_input(msg::ClockTopic::kCameraFrames, *camera_reader); log_failure(kName, g)) return 1;
    if (cfg->vio.gyro)  // the batches due before a step are fed before its pair, whatever DDS's timing
      if (auto g = loop.gate_input(msg::ClockTopic::kImu, *imu_reader); log_failure(kName, g)) return 1;
    if (auto w = loop.wake_on(*camera_reader); log_failure(kName, w)) return 1;
  }
  loop.report_output(msg::ClockTopic::kOdometry, [&] { return odom.header.seq; });
  apply_schedule_entry(kName, "loop", *cfg);
  const auto status_period_ns = static_cast<std::uint64_t>(cfg->status_period_s * 1e9);
  const std::uint64_t end_ns = loop.stop_time_ns(options.duration_s);
  std::uint64_t next_status_ns = loop.now_ns() + status_period_ns;
  std::atomic<bool> done{false};

  auto body = [&](std::uint64_t now_ns) noexcept {
    if (stop.load(std::memory_order_relaxed) || (end_ns != 0 && now_ns >= end_ns)) {
      done.store(true, std::memory_order_relaxed);
      return;
    }
    if (simulated) {
      auto r = take_latest_valid(*sp_reader, sp, sp_rx);
      if (!r) ++dds_errors;
      else if (*r) simulated_source.track(sp);
    }
    if (visual && cfg->vio.gyro) feed_gyro(*imu_reader, *visual, imu_rx, dds_errors, now_ns);
    if (odometry.estimate(now_ns, odom)) {
      if (!odom_writer->publish([&](msg::Odometry& out) noexcept { out = odom; })) ++dds_errors;
      if (visual) {
        auto w = feat_writer->publish([&](msg::Features& f) noexcept { visual->features(++feat_seq, f); });
        if (!w) ++dds_errors;
        const std::uint16_t batches = visual->landmark_batches();
        if (batches > 0) ++lm_snapshot;
        for (std::uint16_t b = 0; b < batches; ++b) {
          auto wl = lm_writer->publish([&](msg::Landmarks& m) noexcept { visual->landmarks(++lm_seq, lm_snapshot, b, m); });
          if (!wl) ++dds_errors;
        }
      }
    }
    if (visual && visual->frame_source().device_lost() != camera_down) {  // rare: a log line is affordable
      camera_down = !camera_down;
      LogLine(kName, camera_down ? LogLevel::kError : LogLevel::kInfo)
          << "camera " << cfg->vio.device
          << (camera_down ? " went away: odometry says lost until it is back (reopened every 1 s)" : " is back");
    }
    if (visual && (visual->error() || visual->finished())) {
      done.store(true, std::memory_order_relaxed);
      return;
    }
    if (simulated && ++tick % 5 == 0) {  // the simulated source tracks nothing: empty features at a fifth of the rate
      auto w = feat_writer->publish([&](msg::Features& f) noexcept {
        stamp(f.header, msg::kFrameCameraLeft, ++feat_seq, now_ns);
        f.image_stamp_ns = now_ns;
        f.count = 0;
      });
      if (!w) ++dds_errors;
    }
    if (now_ns >= next_status_ns) {
      next_status_ns += status_period_ns;
      const std::uint64_t dropped = sp_rx.rejected() + (visual ? visual->rejected_frames() : 0);
      fill_loop_status(status, kName, "loop", ++status_seq, now_ns, loop, dropped, odom_writer->counters());
      if (!status_writer->write(status)) ++dds_errors;
    }
  };
  auto r = loop.run(body, done);
  if (!r) log_line(kName, "error", r.error().text());
  if (!loop.failure().empty()) {
    log_line(kName, "error", loop.failure());
    exit_code = 1;
  }
  if (visual && visual->error()) {
    log_line(kName, "error", visual->error()->message);
    exit_code = 1;
  } else if (visual && visual->finished()) {
    log_line(kName, "info", "frame source finished: end of the recorded sequence");
  }
  std::ostringstream extra;
  extra << "\"odometry_source\":\"" << cfg->vio.source << "\",\"setpoints_received\":" << sp_rx.accepted
        << ",\"dropped\":" << sp_rx.rejected() << ",\"writes\":{\"loaned\":" << odom_writer->counters().loaned
        << ",\"copied\":" << odom_writer->counters().copied << "},\"dds_errors\":" << dds_errors;
  if (visual)
    extra << ",\"frames\":" << visual->frames() << ",\"lost_frames\":" << visual->lost_frames()
          << ",\"rejected_frames\":" << visual->rejected_frames() << ",\"landmark_sets\":" << lm_snapshot
          << ",\"imu_batches\":" << imu_rx.accepted << ",\"imu_rejected\":" << imu_rx.rejected()
          << ",\"gyro_samples\":" << visual->gyro_samples() << ",\"gyro_rejected\":" << visual->gyro_rejected()
          << ",\"camera_read_errors\":" << visual->frame_source().device_counters().read_errors
          << ",\"camera_losses\":" << visual->frame_source().device_counters().device_losses
          << ",\"camera_reopens\":" << visual->frame_source().device_counters().reopens;
  auto path = write_histograms(cfg->log_dir, kName, "loop", loop.stats(), extra.str());
  if (path) log_line(kName, "info", "histograms: " + *path);
  else log_line(kName, "warn", path.error().message);
  log_line(kName, "info", "stopped: " + extra.str());
  return r ? exit_code : 1;
}

}  // namespace apace::rt

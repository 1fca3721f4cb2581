// apace-sim (see sim_process.hpp).
#include "apace/hil/sim_process.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "apace/drivers/cyphal_autopilot.hpp"
#include "apace/hil/imu_sim.hpp"
#include "apace/hil/renderer.hpp"
#include "apace/hil/vehicle.hpp"
#include "apace/rt/messages.hpp"
#include "apace/scenario/scenario.hpp"

namespace apace {

namespace {
constexpr double kSimDtS = 0.002;
constexpr std::uint64_t kMaxCatchUpNs = 200'000'000;  // a stalled loop does not integrate seconds at once

FlatReference reference_of(const rt::msg::Setpoint& sp) noexcept {
  FlatReference r;
  r.p = Eigen::Vector3d(sp.position_m[0], sp.position_m[1], sp.position_m[2]);
  r.v = Eigen::Vector3d(sp.velocity_mps[0], sp.velocity_mps[1], sp.velocity_mps[2]);
  r.a = Eigen::Vector3d(sp.acceleration_mps2[0], sp.acceleration_mps2[1], sp.acceleration_mps2[2]);
  r.yaw_rad = sp.yaw_rad;
  r.yaw_rate_radps = sp.yaw_rate_radps;
  return r;
}

FlatReference reference_of(const drivers::SetpointEnu& sp) noexcept {
  FlatReference r;
  r.p = Eigen::Vector3d(sp.position_enu_m[0], sp.position_enu_m[1], sp.position_enu_m[2]);
  r.v = Eigen::Vector3d(sp.velocity_enu_mps[0], sp.velocity_enu_mps[1], sp.velocity_enu_mps[2]);
  r.a = Eigen::Vector3d(sp.acceleration_enu_mps2[0], sp.acceleration_enu_mps2[1], sp.acceleration_enu_mps2[2]);
  r.yaw_rad = sp.yaw_enu_rad;
  r.yaw_rate_radps = sp.yaw_rate_enu_radps;
  return r;
}

void fill_ground_truth(const VehicleState& s, std::uint64_t seq, std::uint64_t stamp_ns, rt::msg::Odometry& o) noexcept {
  o = rt::msg::Odometry{};
  rt::stamp(o.header, rt::msg::kFrameMapEnu, seq, stamp_ns);
  const Eigen::Quaterniond q = Eigen::Quaterniond(s.R).normalized();
  for (int d = 0; d < 3; ++d) {
    o.position_m[d] = s.p[d];
    o.velocity_mps[d] = s.v[d];
    o.angular_velocity_radps[d] = s.omega[d];
  }
  o.orientation_xyzw[0] = q.x(), o.orientation_xyzw[1] = q.y(), o.orientation_xyzw[2] = q.z(), o.orientation_xyzw[3] = q.w();
  o.estimator_state = static_cast<std::uint8_t>(rt::msg::EstimatorState::kTracking);
  o.source = static_cast<std::uint8_t>(rt::msg::OdometrySource::kGroundTruth);
}
}  // namespace

int run_sim(const rt::CommonOptions& options) {
  using namespace apace::rt;
  constexpr std::string_view kName = "apace-sim";
  const rt::LogDrain log_drain;  // log lines leave from its thread (rt_log.hpp)
  // First: a SIGTERM during a long start-up (world build, renderer) ends the process cleanly.
  const auto& stop = install_stop_signals();
  auto cfg = load_with_overrides(options);
  if (log_failure(kName, cfg)) return 2;
  auto scenario = load_scenario(cfg->scenario);
  if (log_failure(kName, scenario)) return 2;
  const PinholeCamera cam = PinholeCamera::from_spec(scenario->camera);
  if (cam.width_px != static_cast<int>(msg::kImageWidthPx) || cam.height_px != static_cast<int>(msg::kImageHeightPx)) {
    log_line(kName, "error", cfg->scenario + ": camera: CameraFrames_ carries " + std::to_string(msg::kImageWidthPx) + "x" +
                                 std::to_string(msg::kImageHeightPx) + " pairs");
    return 2;
  }
  RenderConfig rc;
  rc.noise_sigma = cfg->sim.image_noise_sigma;
  rc.texture_seed = cfg->sim.texture_seed;
  auto renderer = Renderer::create(*scenario, cam, rc);
  if (log_failure(kName, renderer)) return 2;
  const double camera_rate_hz = cfg->sim.camera_rate_hz > 0 ? cfg->sim.camera_rate_hz : scenario->camera.rate_hz;
  auto transport = open_transport(kName, *cfg);
  if (log_failure(kName, transport)) return 1;
  const Participant& pp = transport->participant;
  auto sp_topic = Topic<msg::Setpoint>::create(pp);
  auto frames_topic = Topic<msg::CameraFrames>::create(pp);
  auto gt_topic = Topic<msg::Odometry>::create(pp, kGroundTruthTopic);
  auto status_topic = Topic<msg::LoopStatus>::create(pp);
  auto imu_topic = Topic<msg::Imu>::create(pp);
  if (log_failure(kName, first_error(sp_topic, frames_topic, gt_topic, status_topic, imu_topic))) return 1;
  auto sp_reader = Reader<msg::Setpoint>::create(pp, *sp_topic);
  auto frames_writer = Writer<msg::CameraFrames>::create(pp, *frames_topic);
  auto gt_writer = Writer<msg::Odometry>::create(pp, *gt_topic);
  auto status_writer = Writer<msg::LoopStatus>::create(pp, *status_topic);
  auto imu_writer = Writer<msg::Imu>::create(pp, *imu_topic);
  if (log_failure(kName, first_error(sp_reader, frames_writer, gt_writer, status_writer, imu_writer))) return 1;
  // sim.setpoint_input: cyphal: the simulated autopilot on the CAN bus apace-setpoint's link uses.
  const bool cyphal_input = cfg->sim.setpoint_input == "cyphal";
  drivers::CyphalAutopilot autopilot;
  if (cyphal_input) {
    drivers::CyphalAutopilotConfig ac;
    ac.iface = cfg->setpoint.link.cyphal.interface;
    ac.node_id = cfg->setpoint.link.cyphal.autopilot_node_id;
    ac.setpoint_subject_id = cfg->setpoint.link.cyphal.subject_id;
    ac.mtu = cfg->setpoint.link.cyphal.mtu;
    if (auto st = autopilot.configure(ac, static_cast<std::int64_t>(monotonic_ns() / 1000)); !st) {
      log_line(kName, "error", "sim.setpoint_input cyphal: " + ac.iface + ": " + st.error().message);
      return 1;
    }
  }
  log_line(kName, "info", "scenario=" + cfg->scenario + " camera_rate_hz=" + std::to_string(camera_rate_hz) +
                              " setpoint_input=" + cfg->sim.setpoint_input +
                              (cyphal_input ? " interface=" + cfg->setpoint.link.cyphal.interface + " node_id=" +
                                                  std::to_string(cfg->setpoint.link.cyphal.autopilot_node_id)
                                            : std::string()) +
                              " (simulated vehicle and rendered stereo camera)");

  VehicleParams vp;
  vp.disturbance_sigma_mps2 = cfg->sim.disturbance_sigma_mps2;
  Rng seeds(cfg->sim.seed);
  QuadrotorSim sim(vp, ControllerGains{}, seeds.next_u64());
  Rng image_noise(seeds.next_u64());
  ImuNoiseConfig imu_config;
  imu_config.rate_hz = 1.0 / kSimDtS;  // one sample per vehicle step
  auto imu = ImuSimulator::create(imu_config, seeds.next_u64());
  if (log_failure(kName, imu)) return 2;
  sim.reset(scenario->start_position_m, scenario->start_yaw_rad);
  const StereoRig rig;
  const Eigen::Isometry3d T_bl = rig.T_body_left(), T_br = rig.T_body_right();
  FlatReference ref;
  ref.p = scenario->start_position_m;
  ref.yaw_rad = scenario->start_yaw_rad;

  msg::Setpoint sp{};
  msg::Odometry gt{};
  msg::Imu imu_batch{};
  std::uint64_t imu_seq = 0;
  msg::LoopStatus status{};
  ReceiveCounters sp_rx;
  std::uint64_t dds_errors = 0, frames_seq = 0, gt_seq = 0, status_seq = 0;
  std::uint64_t sim_ns = 0;
  bool failed = false;
  std::string failure;

  apply_schedule_entry(kName, "loop", *cfg);
  PeriodicLoop loop(static_cast<std::int64_t>(1e9 / camera_rate_hz));
  const auto status_period_ns = static_cast<std::uint64_t>(cfg->status_period_s * 1e9);
  const std::uint64_t end_ns = stop_time_ns(options.duration_s);
  std::uint64_t next_status_ns = monotonic_ns() + status_period_ns;
  std::atomic<bool> done{false};

  auto step = [&](std::uint64_t now_ns) {
    if (cyphal_input) {
      if (autopilot.poll(static_cast<std::int64_t>(now_ns / 1000))) ref = reference_of(autopilot.latest());
    } else if (auto r = take_latest_valid(*sp_reader, sp, sp_rx); !r) {
      ++dds_errors;
    } else if (*r) {
      ref = reference_of(sp);
    }
    if (sim_ns == 0) sim_ns = now_ns;
    sim_ns = std::max(sim_ns, now_ns - std::min(now_ns - sim_ns, kMaxCatchUpNs));
    // The IMU samples each step (the acceleration the step applied); batches go out when full
    // and after the steps. A catch-up cut leaves a gap in them, as a stalled driver would.
    const auto publish_imu = [&] {
      stamp(imu_batch.header, msg::kFrameBodyFlu, ++imu_seq, imu_batch.samples[imu_batch.count - 1].stamp_ns);
      if (!imu_writer->write(imu_batch)) ++dds_errors;
      imu_batch.count = 0;
    };
    while (sim_ns + static_cast<std::uint64_t>(kSimDtS * 1e9) <= now_ns) {
      const Eigen::Vector3d v_before = sim.state().v;
      sim.step(ref, kSimDtS);
      sim_ns += static_cast<std::uint64_t>(kSimDtS * 1e9);
      if (!cfg->sim.imu) continue;
      auto s = imu->sample(static_cast<double>(sim_ns) * 1e-9, sim.state(), (sim.state().v - v_before) / kSimDtS);
      if (!s) continue;  // a diverged state: caught below
      msg::ImuSample& out = imu_batch.samples[imu_batch.count++];
      out.stamp_ns = sim_ns;
      for (int d = 0; d < 3; ++d) out.angular_velocity_radps[d] = s->gyro_body_radps[d], out.linear_acceleration_mps2[d] = s->accel_body_mps2[d];
      if (imu_batch.count == msg::kMaxImuSamples) publish_imu();
    }
    if (imu_batch.count > 0) publish_imu();
    const VehicleState& st = sim.state();
    if (!st.p.allFinite() || !st.R.allFinite()) {
      failed = true, failure = "vehicle state diverged";
      done.store(true, std::memory_order_relaxed);
      return;
    }
    fill_ground_truth(st, ++gt_seq, now_ns, gt);
    if (!gt_writer->write(gt)) ++dds_errors;

    Eigen::Isometry3d T_wb = Eigen::Isometry3d::Identity();
    T_wb.linear() = st.R;
    T_wb.translation() = st.p;
    Status rendered;
    auto w = frames_writer->publish([&](msg::CameraFrames& f) {
      stamp(f.header, msg::kFrameCameraLeft, ++frames_seq, now_ns);
      f.width_px = msg::kImageWidthPx;
      f.height_px = msg::kImageHeightPx;
      f.exposure_ns = 0;
      cv::Mat left(cam.height_px, cam.width_px, CV_8UC1, f.left), right(cam.height_px, cam.width_px, CV_8UC1, f.right);
      rendered = renderer->render(T_wb * T_bl, &image_noise, &left, nullptr);
      if (rendered) rendered = renderer->render(T_wb * T_br, &image_noise, &right, nullptr);
    });
    if (!w) ++dds_errors;
    if (!rendered) {
      std::ostringstream where;
      where << "at (" << st.p.x() << ", " << st.p.y() << ", " << st.p.z() << "): " << rendered.error().message;
      failed = true, failure = where.str();
      done.store(true, std::memory_order_relaxed);
      return;
    }
    if (now_ns >= next_status_ns) {
      next_status_ns += status_period_ns;
      fill_loop_status(status, kName, "loop", ++status_seq, now_ns, loop, sp_rx.rejected(), frames_writer->counters());
      if (!status_writer->write(status)) ++dds_errors;
    }
  };
  // The loop runs noexcept: an exception from OpenCV or an allocation ends the simulation cleanly.
  auto body = [&](std::uint64_t now_ns) noexcept {
    if (stop.load(std::memory_order_relaxed) || (end_ns != 0 && now_ns >= end_ns)) {
      done.store(true, std::memory_order_relaxed);
      return;
    }
    try {
      step(now_ns);
    } catch (const std::exception& e) {
      failed = true;
      failure = e.what();
      done.store(true, std::memory_order_relaxed);
    }
  };
  auto r = loop.run(body, done);
  if (!r) log_line(kName, "error", r.error().text());
  if (failed) log_line(kName, "error", "simulation stopped: " + failure);
  std::ostringstream extra;
  extra << "\"frames\":" << frames_seq << ",\"setpoints_received\":" << (cyphal_input ? autopilot.counters().setpoints : sp_rx.accepted)
        << ",\"dropped\":" << (cyphal_input ? autopilot.counters().malformed : sp_rx.rejected())
        << ",\"writes\":{\"loaned\":" << frames_writer->counters().loaned << ",\"copied\":" << frames_writer->counters().copied
        << "},\"dds_errors\":" << dds_errors;
  auto path = write_histograms(cfg->log_dir, kName, "loop", loop.stats(), extra.str());
  if (path) log_line(kName, "info", "histograms: " + *path);
  else log_line(kName, "warn", path.error().message);
  log_line(kName, "info", "stopped: " + extra.str());
  return r && !failed ? 0 : 1;
}

}  // namespace apace

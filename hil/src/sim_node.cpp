// apace-sim (see sim_process.hpp).
#include "apace/hil/sim_process.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>

#include "apace/drivers/cyphal_autopilot.hpp"
#include "apace/hil/imu_sim.hpp"
#include "apace/hil/renderer.hpp"
#include "apace/hil/vehicle.hpp"
#include "apace/rt/messages.hpp"
#include "apace/rt/node_runner.hpp"
#include "apace/scenario/scenario.hpp"

namespace apace {

namespace {
using namespace apace::rt;
constexpr std::string_view kName = "apace-sim";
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

// What the simulated world is: the scenario's room, rendered by the rig's cameras, and the
// vehicle with its IMU, flown from the setpoint topic or the simulated Cyphal autopilot.
class SimNode final : public Node {
 public:
  StartStatus configure(NodeContext& ctx) override {
    const ProcessConfig& cfg = ctx.config();
    cfg_ = &cfg;
    auto scenario = load_scenario(cfg.scenario);
    if (!scenario) return bad_config(scenario.error().message);
    cam_ = PinholeCamera::from_spec(scenario->camera);
    if (cam_.width_px != static_cast<int>(msg::kImageWidthPx) || cam_.height_px != static_cast<int>(msg::kImageHeightPx))
      return bad_config(cfg.scenario + ": camera: CameraFrames_ carries " + std::to_string(msg::kImageWidthPx) + "x" +
                        std::to_string(msg::kImageHeightPx) + " pairs");
    RenderConfig rc;
    rc.noise_sigma = cfg.sim.image_noise_sigma;
    rc.texture_seed = cfg.sim.texture_seed;
    auto renderer = Renderer::create(*scenario, cam_, rc);
    if (!renderer) return bad_config(renderer.error().message);
    renderer_.emplace(std::move(*renderer));
    if (auto s = open_topics(ctx); !s) return s;
    if (auto s = open_autopilot(cfg); !s) return s;
    if (auto s = make_vehicle(cfg, *scenario); !s) return s;
    const double camera_rate_hz = cfg.sim.camera_rate_hz > 0 ? cfg.sim.camera_rate_hz : scenario->camera.rate_hz;
    log_start(cfg, camera_rate_hz);
    ctx.set_period_ns(static_cast<std::int64_t>(1e9 / camera_rate_hz));
    ctx.set_monotonic_only();  // the simulator keeps wall-clock time whatever clock.source says
    return {};
  }

  // The loop runs noexcept: an exception from OpenCV or an allocation ends the simulation cleanly.
  StepResult step(std::uint64_t now_ns) noexcept override {
    try {
      return simulate(now_ns) ? StepResult::kContinue : StepResult::kStop;
    } catch (const std::exception& e) {
      fail(e.what());
      return StepResult::kStop;
    }
  }

  std::uint64_t dropped_messages() const noexcept override { return sp_->counters().rejected(); }
  WriteCounters main_writes() const noexcept override { return frames_pub_->counters(); }

  int finish() override {
    if (!failed_) return 0;
    log_line(kName, "error", "simulation stopped: " + failure_);
    return 1;
  }

  void summarize(std::ostream& json) const override {
    json << "\"frames\":" << frames_seq_
         << ",\"setpoints_received\":" << (cyphal_input_ ? autopilot_.counters().setpoints : sp_->counters().accepted)
         << ",\"dropped\":" << (cyphal_input_ ? autopilot_.counters().malformed : sp_->counters().rejected())
         << ",\"writes\":{\"loaned\":" << frames_pub_->counters().loaned
         << ",\"copied\":" << frames_pub_->counters().copied << "}";
  }

 private:
  StartStatus open_topics(NodeContext& ctx) {
    auto sp = ctx.subscribe<msg::Setpoint>();
    auto frames = ctx.advertise<msg::CameraFrames>();
    auto gt = ctx.advertise<msg::Odometry>(kGroundTruthTopic);
    auto imu = ctx.advertise<msg::Imu>();
    if (auto s = first_error(sp, frames, gt, imu); !s) return cannot_start(s.error().message);
    sp_.emplace(std::move(*sp)), frames_pub_.emplace(std::move(*frames)), gt_pub_.emplace(std::move(*gt));
    imu_pub_.emplace(std::move(*imu));
    return {};
  }

  // sim.setpoint_input: cyphal: the simulated autopilot on the CAN bus apace-setpoint's link uses.
  StartStatus open_autopilot(const ProcessConfig& cfg) {
    cyphal_input_ = cfg.sim.setpoint_input == "cyphal";
    if (!cyphal_input_) return {};
    drivers::CyphalAutopilotConfig ac;
    ac.iface = cfg.setpoint.link.cyphal.interface;
    ac.node_id = cfg.setpoint.link.cyphal.autopilot_node_id;
    ac.setpoint_subject_id = cfg.setpoint.link.cyphal.subject_id;
    ac.mtu = cfg.setpoint.link.cyphal.mtu;
    if (auto st = autopilot_.configure(ac, static_cast<std::int64_t>(monotonic_ns() / 1000)); !st)
      return cannot_start("sim.setpoint_input cyphal: " + ac.iface + ": " + st.error().message);
    return {};
  }

  StartStatus make_vehicle(const ProcessConfig& cfg, const Scenario& scenario) {
    VehicleParams vp;
    vp.disturbance_sigma_mps2 = cfg.sim.disturbance_sigma_mps2;
    Rng seeds(cfg.sim.seed);
    sim_.emplace(vp, ControllerGains{}, seeds.next_u64());
    image_noise_.emplace(seeds.next_u64());
    ImuNoiseConfig imu_config;
    imu_config.rate_hz = 1.0 / kSimDtS;  // one sample per vehicle step
    auto imu = ImuSimulator::create(imu_config, seeds.next_u64());
    if (!imu) return bad_config(imu.error().message);
    imu_.emplace(std::move(*imu));
    sim_->reset(scenario.start_position_m, scenario.start_yaw_rad);
    ref_.p = scenario.start_position_m;
    ref_.yaw_rad = scenario.start_yaw_rad;
    return {};
  }

  void log_start(const ProcessConfig& cfg, double camera_rate_hz) const {
    log_line(kName, "info", "scenario=" + cfg.scenario + " camera_rate_hz=" + std::to_string(camera_rate_hz) +
                                " setpoint_input=" + cfg.sim.setpoint_input +
                                (cyphal_input_ ? " interface=" + cfg.setpoint.link.cyphal.interface + " node_id=" +
                                                     std::to_string(cfg.setpoint.link.cyphal.autopilot_node_id)
                                               : std::string()) +
                                " (simulated vehicle and rendered stereo camera)");
  }

  void fail(std::string why) {
    failed_ = true;
    failure_ = std::move(why);
  }

  // One camera period: the vehicle up to now, its IMU, ground truth and the rendered pair.
  // False (failure_ set) when the vehicle diverged or left what the renderer can draw.
  bool simulate(std::uint64_t now_ns) {
    if (cyphal_input_) {
      if (autopilot_.poll(static_cast<std::int64_t>(now_ns / 1000))) ref_ = reference_of(autopilot_.latest());
    } else if (sp_->update()) {
      ref_ = reference_of(sp_->get());
    }
    integrate(now_ns);
    const VehicleState& st = sim_->state();
    if (!st.p.allFinite() || !st.R.allFinite()) {
      fail("vehicle state diverged");
      return false;
    }
    fill_ground_truth(st, ++gt_seq_, now_ns, gt_);
    gt_pub_->write(gt_);
    return render(st, now_ns);
  }

  // The vehicle in 2 ms steps up to now. The IMU samples each step (the acceleration the step
  // applied); batches go out when full and after the steps. A catch-up cut leaves a gap in
  // them, as a stalled driver would.
  void integrate(std::uint64_t now_ns) {
    if (sim_ns_ == 0) sim_ns_ = now_ns;
    sim_ns_ = std::max(sim_ns_, now_ns - std::min(now_ns - sim_ns_, kMaxCatchUpNs));
    constexpr auto kStepNs = static_cast<std::uint64_t>(kSimDtS * 1e9);
    while (sim_ns_ + kStepNs <= now_ns) {
      const Eigen::Vector3d v_before = sim_->state().v;
      sim_->step(ref_, kSimDtS);
      sim_ns_ += kStepNs;
      if (!cfg_->sim.imu) continue;
      auto s = imu_->sample(static_cast<double>(sim_ns_) * 1e-9, sim_->state(), (sim_->state().v - v_before) / kSimDtS);
      if (!s) continue;  // a diverged state: caught by the caller
      msg::ImuSample& out = imu_batch_.samples[imu_batch_.count++];
      out.stamp_ns = sim_ns_;
      for (int d = 0; d < 3; ++d)
        out.angular_velocity_radps[d] = s->gyro_body_radps[d], out.linear_acceleration_mps2[d] = s->accel_body_mps2[d];
      if (imu_batch_.count == msg::kMaxImuSamples) publish_imu();
    }
    if (imu_batch_.count > 0) publish_imu();
  }

  void publish_imu() noexcept {
    stamp(imu_batch_.header, msg::kFrameBodyFlu, ++imu_seq_, imu_batch_.samples[imu_batch_.count - 1].stamp_ns);
    imu_pub_->write(imu_batch_);
    imu_batch_.count = 0;
  }

  bool render(const VehicleState& st, std::uint64_t now_ns) {
    Eigen::Isometry3d T_wb = Eigen::Isometry3d::Identity();
    T_wb.linear() = st.R;
    T_wb.translation() = st.p;
    const Eigen::Isometry3d T_bl = rig_.T_body_left(), T_br = rig_.T_body_right();
    Status rendered;
    frames_pub_->publish([&](msg::CameraFrames& f) {
      stamp(f.header, msg::kFrameCameraLeft, ++frames_seq_, now_ns);
      f.width_px = msg::kImageWidthPx;
      f.height_px = msg::kImageHeightPx;
      f.exposure_ns = 0;
      cv::Mat left(cam_.height_px, cam_.width_px, CV_8UC1, f.left), right(cam_.height_px, cam_.width_px, CV_8UC1, f.right);
      rendered = renderer_->render(T_wb * T_bl, &*image_noise_, &left, nullptr);
      if (rendered) rendered = renderer_->render(T_wb * T_br, &*image_noise_, &right, nullptr);
    });
    if (rendered) return true;
    std::ostringstream where;
    where << "at (" << st.p.x() << ", " << st.p.y() << ", " << st.p.z() << "): " << rendered.error().message;
    fail(where.str());
    return false;
  }

  const ProcessConfig* cfg_ = nullptr;
  PinholeCamera cam_{};
  std::optional<Renderer> renderer_;
  std::optional<Subscription<msg::Setpoint>> sp_;
  std::optional<Publication<msg::CameraFrames>> frames_pub_;
  std::optional<Publication<msg::Odometry>> gt_pub_;
  std::optional<Publication<msg::Imu>> imu_pub_;
  bool cyphal_input_ = false;
  drivers::CyphalAutopilot autopilot_;
  std::optional<QuadrotorSim> sim_;
  std::optional<Rng> image_noise_;
  std::optional<ImuSimulator> imu_;
  const StereoRig rig_{};
  FlatReference ref_;
  msg::Odometry gt_{};
  msg::Imu imu_batch_{};
  std::uint64_t imu_seq_ = 0, frames_seq_ = 0, gt_seq_ = 0, sim_ns_ = 0;
  bool failed_ = false;
  std::string failure_;
};
}  // namespace

int run_sim(const rt::CommonOptions& options) {
  return rt::run_node(kName, options, [] { return std::make_unique<SimNode>(); });
}

}  // namespace apace

#include "apace/drivers/px4_link.hpp"

#include <cmath>
#include <limits>

#include "apace/drivers/frame_conversion.hpp"

namespace apace::drivers {

namespace px4 {
std::string topic_name(const std::string& ns, const char* direction, const char* name, const std::string& suffix) {
  std::string t = "rt/";
  if (!ns.empty()) t += ns + "/";
  return t + "fmu/" + direction + "/" + name + suffix;
}
}  // namespace px4

namespace {
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
bool plain_name(const std::string& s) {
  for (const char ch : s)
    if (!((ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '_')) return false;
  return true;
}
}  // namespace

Status Px4Link::configure(const rt::Participant& participant, const Px4LinkConfig& config, std::int64_t now_us) {
  if (!plain_name(config.topic_namespace) || !plain_name(config.topic_suffix))
    return make_error(ErrorCode::kInvalidArgument, "px4 link: namespace and suffix take letters, digits and '_' only");
  if (config.offboard_period_us <= 0 || config.offboard_period_us >= 500'000)
    return make_error(ErrorCode::kInvalidArgument, "px4 link: OffboardControlMode must go out faster than 2 Hz");
  if (config.stale_after_us <= 0 || config.lost_after_us < config.stale_after_us || config.max_samples_per_poll < 1)
    return make_error(ErrorCode::kInvalidArgument, "px4 link: need 0 < stale_after <= lost_after");
  const std::string& ns = config.topic_namespace;
  const std::string& sfx = config.topic_suffix;
  setpoint_topic_ = px4::topic_name(ns, "in", "trajectory_setpoint", sfx);
  auto spt = rt::Topic<px4::TrajectorySetpoint>::create(participant, setpoint_topic_);
  auto mt = rt::Topic<px4::OffboardControlMode>::create(participant, px4::topic_name(ns, "in", "offboard_control_mode", sfx));
  auto st = rt::Topic<px4::VehicleStatus>::create(participant, px4::topic_name(ns, "out", "vehicle_status", sfx));
  auto ot = rt::Topic<px4::VehicleOdometry>::create(participant, px4::topic_name(ns, "out", "vehicle_odometry", sfx));
  if (!spt) return Unexpected<Error>{spt.error()};
  if (!mt) return Unexpected<Error>{mt.error()};
  if (!st) return Unexpected<Error>{st.error()};
  if (!ot) return Unexpected<Error>{ot.error()};
  auto spw = rt::Writer<px4::TrajectorySetpoint>::create(participant, *spt);
  auto mw = rt::Writer<px4::OffboardControlMode>::create(participant, *mt);
  auto sr = rt::Reader<px4::VehicleStatus>::create(participant, *st);
  auto orr = rt::Reader<px4::VehicleOdometry>::create(participant, *ot);
  if (!spw) return Unexpected<Error>{spw.error()};
  if (!mw) return Unexpected<Error>{mw.error()};
  if (!sr) return Unexpected<Error>{sr.error()};
  if (!orr) return Unexpected<Error>{orr.error()};
  sp_topic_ = std::move(*spt);
  mode_topic_ = std::move(*mt);
  status_topic_ = std::move(*st);
  odom_topic_ = std::move(*ot);
  sp_writer_ = std::move(*spw);
  mode_writer_ = std::move(*mw);
  status_reader_ = std::move(*sr);
  odom_reader_ = std::move(*orr);
  config_ = config;
  autopilot_ = AutopilotState{};
  counters_ = LinkCounters{};
  next_mode_us_ = now_us;
  offset_valid_ = false;
  configured_ = true;
  return {};
}

std::uint64_t Px4Link::autopilot_time_us(std::int64_t local_us) const noexcept {
  const std::int64_t t = local_us + (offset_valid_ ? offset_us_ : 0);
  return t < 0 ? 0 : static_cast<std::uint64_t>(t);
}

SendResult Px4Link::send_setpoint(const SetpointEnu& sp, std::int64_t now_us) noexcept {
  if (!configured_) return SendResult::kInvalid;
  (void)now_us;
  px4::TrajectorySetpoint m{};
  m.timestamp = autopilot_time_us(sp.time_us);
  const Vec3 p = enu_to_ned(sp.position_enu_m);
  const Vec3 v = enu_to_ned(sp.velocity_enu_mps);
  const Vec3 a = enu_to_ned(sp.acceleration_enu_mps2);
  for (int i = 0; i < 3; ++i) {
    m.position[i] = static_cast<float>(p[static_cast<std::size_t>(i)]);
    m.velocity[i] = static_cast<float>(v[static_cast<std::size_t>(i)]);
    m.acceleration[i] = static_cast<float>(a[static_cast<std::size_t>(i)]);
    m.jerk[i] = kNaN;  // not controlled (PX4 logs it only)
  }
  m.yaw = static_cast<float>(yaw_enu_to_ned(sp.yaw_enu_rad));
  m.yawspeed = static_cast<float>(yaw_rate_enu_to_ned(sp.yaw_rate_enu_radps));
  last_sent_ = m;
  if (!sp_writer_.write(m)) {
    ++counters_.dropped;
    return SendResult::kIoError;
  }
  ++counters_.sent_transfers;
  return SendResult::kOk;
}

void Px4Link::publish_offboard_mode(std::int64_t now_us) noexcept {
  px4::OffboardControlMode m{};
  m.timestamp = autopilot_time_us(now_us);
  // Our setpoints carry position, velocity and acceleration (a full kinematic state).
  m.position = true;
  m.velocity = true;
  m.acceleration = true;
  if (mode_writer_.write(m)) ++counters_.sent_frames;
  else ++counters_.dropped;
}

void Px4Link::on_status(const px4::VehicleStatus& s, std::int64_t now_us) noexcept {
  autopilot_.heard = true;
  autopilot_.last_heartbeat_us = now_us;
  VehicleState& v = autopilot_.vehicle;
  v.known = true;
  v.arming_state = s.arming_state;
  v.nav_state = s.nav_state;
  v.armed = s.arming_state == px4::kArmingStateArmed;
  v.offboard = s.nav_state == px4::kNavStateOffboard;
  v.failsafe = s.failsafe;
  v.timestamp_us = s.timestamp;
  // Autopilot clock offset: the receive delay only makes it look smaller, so keep the
  // largest seen within 2 s (then start over, in case the autopilot rebooted).
  if (s.timestamp != 0) {
    const std::int64_t m = static_cast<std::int64_t>(s.timestamp) - now_us;
    if (!offset_valid_ || m > offset_us_ || now_us - offset_updated_us_ > 2'000'000) {
      offset_us_ = m;
      offset_updated_us_ = now_us;
    }
    offset_valid_ = true;
  }
}

void Px4Link::on_odometry(const px4::VehicleOdometry& o, std::int64_t now_us) noexcept {
  VehicleOdometryNed& d = autopilot_.odometry;
  bool finite = true;
  for (int i = 0; i < 3; ++i) finite = finite && std::isfinite(o.position[i]) && std::isfinite(o.velocity[i]);
  for (int i = 0; i < 4; ++i) finite = finite && std::isfinite(o.q[i]);
  if (o.pose_frame != px4::kPoseFrameNed || o.velocity_frame != px4::kVelocityFrameNed || !finite) {
    ++counters_.malformed;  // not a frame we convert (FRD / body velocity) or invalid fields
    return;
  }
  d.known = true;
  d.received_us = now_us;
  d.timestamp_us = o.timestamp;
  for (std::size_t i = 0; i < 3; ++i) {
    d.position_ned_m[i] = o.position[i];
    d.velocity_ned_mps[i] = o.velocity[i];
  }
  for (std::size_t i = 0; i < 4; ++i) d.q_frd_to_ned_wxyz[i] = o.q[i];
}

void Px4Link::poll(std::int64_t now_us) noexcept {
  if (!configured_) return;
  if (take_due(now_us, config_.offboard_period_us, next_mode_us_)) publish_offboard_mode(now_us);
  for (int i = 0; i < config_.max_samples_per_poll; ++i) {
    auto r = status_reader_.take_visit([&](const px4::VehicleStatus& s) {
      ++counters_.received_transfers;
      on_status(s, now_us);
    });
    if (!r || *r == 0) break;
  }
  for (int i = 0; i < config_.max_samples_per_poll; ++i) {
    auto r = odom_reader_.take_visit([&](const px4::VehicleOdometry& o) {
      ++counters_.received_frames;
      on_odometry(o, now_us);
    });
    if (!r || *r == 0) break;
  }
}

LinkHealth Px4Link::health(std::int64_t now_us) const noexcept {
  LinkHealth h;
  h.counters = counters_;
  h.time_offset_valid = offset_valid_ && now_us - offset_updated_us_ <= 3'000'000 + config_.lost_after_us;
  h.time_offset_us = offset_us_;
  if (!autopilot_.heard) return h;
  h.heartbeat_age_us = now_us - autopilot_.last_heartbeat_us;
  if (h.heartbeat_age_us > config_.lost_after_us) h.state = LinkState::kLost;
  else if (h.heartbeat_age_us > config_.stale_after_us) h.state = LinkState::kStale;
  else h.state = LinkState::kConnected;
  return h;
}

}  // namespace apace::drivers

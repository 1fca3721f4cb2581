// px4_peer (test helper): stands where PX4 and its uXRCE-DDS agent would, on Cyclone DDS.
// Subscribes to the fmu/in topics by PX4's names and prints what arrives as JSON lines
// (every writer discovered on them with its type name, trajectory_setpoint and
// offboard_control_mode fields and rates); publishes fake fmu/out/vehicle_status and
// fmu/out/vehicle_odometry with PX4's QoS, its clock being CLOCK_MONOTONIC minus an origin.
//   px4_peer --domain N --config XML [--duration S] [--namespace NS] [--suffix SFX]
//            [--arming-state A] [--nav-state N] [--failsafe]
#include <dds/dds.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

#include "apace/drivers/px4_messages.hpp"
#include "apace/rt/periodic_loop.hpp"

namespace px4 = apace::drivers::px4;
using namespace apace::rt;

namespace {
std::int64_t mono_us() { return static_cast<std::int64_t>(monotonic_ns() / 1000); }

void print_publications(dds_entity_t reader) {
  void* buf[16] = {nullptr};
  dds_sample_info_t info[16];
  const dds_return_t n = dds_take(reader, buf, info, 16, 16);
  for (dds_return_t i = 0; i < n; ++i) {
    if (!info[i].valid_data) continue;
    const auto* e = static_cast<const dds_builtintopic_endpoint_t*>(buf[i]);
    if (std::strstr(e->topic_name, "fmu/") == nullptr) continue;
    std::printf("{\"event\":\"publication\",\"topic\":\"%s\",\"type\":\"%s\"}\n", e->topic_name, e->type_name);
    std::fflush(stdout);
  }
  if (n > 0) dds_return_loan(reader, buf, n);
}
}  // namespace

int main(int argc, char** argv) {
  std::uint32_t domain = 0;
  std::string config, ns, suffix;
  double duration_s = 10.0;
  int arming_state = 2, nav_state = 14;
  bool failsafe = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : "";
    if (a == "--help") {
      std::printf("px4_peer --domain N --config XML [--duration S] [--namespace NS] [--suffix SFX] "
                  "[--arming-state A] [--nav-state N] [--failsafe]\n");
      return 0;
    }
    if (a == "--version") {
      std::printf("px4_peer (apace test helper)\n");
      return 0;
    }
    if (a == "--failsafe") {
      failsafe = true;
      continue;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "px4_peer: %s needs a value\n", a.c_str());
      return 2;
    }
    ++i;
    if (a == "--domain") domain = static_cast<std::uint32_t>(std::atoi(v));
    else if (a == "--config") config = v;
    else if (a == "--duration") duration_s = std::atof(v);
    else if (a == "--namespace") ns = v;
    else if (a == "--suffix") suffix = v;
    else if (a == "--arming-state") arming_state = std::atoi(v);
    else if (a == "--nav-state") nav_state = std::atoi(v);
    else {
      std::fprintf(stderr, "px4_peer: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  auto p = Participant::create({domain, config});
  if (!p) {
    std::fprintf(stderr, "px4_peer: %s\n", p.error().message.c_str());
    return 1;
  }
  auto spt = Topic<px4::TrajectorySetpoint>::create(*p, px4::topic_name(ns, "in", "trajectory_setpoint", suffix));
  auto mt = Topic<px4::OffboardControlMode>::create(*p, px4::topic_name(ns, "in", "offboard_control_mode", suffix));
  auto st = Topic<px4::VehicleStatus>::create(*p, px4::topic_name(ns, "out", "vehicle_status", suffix));
  auto ot = Topic<px4::VehicleOdometry>::create(*p, px4::topic_name(ns, "out", "vehicle_odometry", suffix));
  if (!spt || !mt || !st || !ot) {
    std::fprintf(stderr, "px4_peer: topic creation failed\n");
    return 1;
  }
  // What PX4's client creates: readers best effort / volatile, writers best effort / transient local.
  auto sp_r = Reader<px4::TrajectorySetpoint>::create(*p, *spt);
  auto mode_r = Reader<px4::OffboardControlMode>::create(*p, *mt);
  auto status_w = Writer<px4::VehicleStatus>::create(*p, *st);
  auto odom_w = Writer<px4::VehicleOdometry>::create(*p, *ot);
  if (!sp_r || !mode_r || !status_w || !odom_w) {
    std::fprintf(stderr, "px4_peer: reader/writer creation failed\n");
    return 1;
  }
  const dds_entity_t pubs = dds_create_reader(p->get(), DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr);
  const std::int64_t origin = mono_us() - 1;  // the autopilot's clock: µs since its "boot"
  std::printf("{\"event\":\"peer_ready\",\"clock_origin_mono_us\":%lld}\n", static_cast<long long>(origin));
  std::fflush(stdout);

  const std::int64_t end = mono_us() + static_cast<std::int64_t>(duration_s * 1e6);
  std::int64_t next_status = 0, next_odom = 0, last_mode = 0, max_mode_gap = 0;
  std::uint64_t setpoints = 0, modes = 0;
  px4::TrajectorySetpoint sp{};
  px4::OffboardControlMode mode{};
  while (mono_us() < end) {
    const std::int64_t now = mono_us();
    if (pubs > 0) print_publications(pubs);
    if (now >= next_status) {
      px4::VehicleStatus s{};
      s.timestamp = static_cast<std::uint64_t>(now - origin);
      s.arming_state = static_cast<std::uint8_t>(arming_state);
      s.nav_state = static_cast<std::uint8_t>(nav_state);
      s.nav_state_user_intention = s.nav_state;
      s.failsafe = failsafe;
      s.vehicle_type = 1;  // rotary wing
      s.pre_flight_checks_pass = true;
      (void)status_w->write(s);
      next_status = now + 200'000;  // 5 Hz
    }
    if (now >= next_odom) {
      px4::VehicleOdometry o{};
      o.timestamp = o.timestamp_sample = static_cast<std::uint64_t>(now - origin);
      o.pose_frame = px4::kPoseFrameNed;
      o.velocity_frame = px4::kVelocityFrameNed;
      o.position[0] = 1.0f;
      o.position[1] = 2.0f;
      o.position[2] = -3.0f;
      o.q[0] = 1.0f;
      o.quality = 100;
      (void)odom_w->write(o);
      next_odom = now + 20'000;  // 50 Hz
    }
    for (;;) {
      auto r = sp_r->take(sp);
      if (!r || !*r) break;
      ++setpoints;
      if (setpoints == 1 || setpoints % 50 == 0) {
        const std::int64_t ap_now = mono_us() - origin;
        std::printf("{\"event\":\"trajectory_setpoint\",\"n\":%llu,\"timestamp\":%llu,\"timestamp_error_us\":%lld,"
                    "\"position\":[%.4f,%.4f,%.4f],\"velocity\":[%.4f,%.4f,%.4f],\"acceleration\":[%.4f,%.4f,%.4f],"
                    "\"jerk_nan\":%s,\"yaw\":%.5f,\"yawspeed\":%.5f}\n",
                    static_cast<unsigned long long>(setpoints), static_cast<unsigned long long>(sp.timestamp),
                    static_cast<long long>(ap_now - static_cast<std::int64_t>(sp.timestamp)), sp.position[0],
                    sp.position[1], sp.position[2], sp.velocity[0], sp.velocity[1], sp.velocity[2], sp.acceleration[0],
                    sp.acceleration[1], sp.acceleration[2],
                    (std::isnan(sp.jerk[0]) && std::isnan(sp.jerk[1]) && std::isnan(sp.jerk[2])) ? "true" : "false",
                    sp.yaw, sp.yawspeed);
        std::fflush(stdout);
      }
    }
    for (;;) {
      auto r = mode_r->take(mode);
      if (!r || !*r) break;
      const std::int64_t t = mono_us();
      if (modes > 0 && t - last_mode > max_mode_gap) max_mode_gap = t - last_mode;
      last_mode = t;
      if (++modes == 1) {
        std::printf("{\"event\":\"offboard_control_mode\",\"timestamp\":%llu,\"position\":%d,\"velocity\":%d,"
                    "\"acceleration\":%d,\"attitude\":%d,\"body_rate\":%d,\"thrust_and_torque\":%d,"
                    "\"direct_actuator\":%d}\n",
                    static_cast<unsigned long long>(mode.timestamp), mode.position, mode.velocity, mode.acceleration,
                    mode.attitude, mode.body_rate, mode.thrust_and_torque, mode.direct_actuator);
        std::fflush(stdout);
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  std::printf("{\"event\":\"peer_done\",\"setpoints\":%llu,\"offboard_modes\":%llu,\"max_offboard_gap_ms\":%lld}\n",
              static_cast<unsigned long long>(setpoints), static_cast<unsigned long long>(modes),
              static_cast<long long>(max_mode_gap / 1000));
  return 0;
}

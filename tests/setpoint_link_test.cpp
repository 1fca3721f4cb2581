// Integration (label integration): apace-setpoint hands its setpoints to an autopilot link.
//  - Cyphal: the real apace-setpoint (with apace-vio as odometry source) -> Cyphal/CAN over the
//    Unix virtual bus (`apace-can bus`, started here) -> `apace-can sim-autopilot`, which
//    decodes the setpoints and answers with heartbeats. The autopilot is then killed: the
//    link reports loss within three heartbeat periods (rt/apace/autopilot/status and the log)
//    while the setpoints keep coming at rate.
//  - In-process: the setpoint loop with the link active allocates nothing after start-up.
// Every process is started and stopped by PID with deadlines.
#include <gtest/gtest.h>

#include <cmath>
#include <regex>
#include <sstream>

#include "apace/drivers/cyphal_link.hpp"
#include "apace/drivers/frame_conversion.hpp"
#include "apace/drivers/px4_link.hpp"
#include "apace/drivers/setpoint_link.hpp"
#include "apace/guidance/setpoint_generator.hpp"
#include "apace/rt/guidance_messages.hpp"
#include "rt_observer.hpp"
#include "support/alloc_counter.hpp"

namespace apace::rt::testing {
namespace {

namespace dr = apace::drivers;

// Collects rt/apace/autopilot/status on its own participant.
class StatusWatcher {
 public:
  StatusWatcher(std::uint32_t domain) {
    p_ = must(Participant::create({domain, udp_config()}));
    topic_ = must(Topic<msg::AutopilotStatus>::create(p_));
    reader_ = must(Reader<msg::AutopilotStatus>::create(p_, topic_));
  }
  void poll() {
    msg::AutopilotStatus s{};
    for (;;) {
      auto r = reader_.take(s);
      if (!r || !*r) break;
      if (check(s) == Rejection::kNone) statuses_.push_back(s);
    }
  }
  // The first status in `state` at or after index `from`, or -1 within the timeout.
  int wait_state(msg::AutopilotLinkState state, double timeout_s, std::size_t from = 0) {
    const std::uint64_t end = monotonic_ns() + static_cast<std::uint64_t>(timeout_s * 1e9);
    for (;;) {
      poll();
      for (std::size_t i = from; i < statuses_.size(); ++i)
        if (statuses_[i].link_state == static_cast<std::uint8_t>(state)) return static_cast<int>(i);
      if (monotonic_ns() >= end) return -1;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  const std::vector<msg::AutopilotStatus>& all() const { return statuses_; }

 private:
  Participant p_;
  Topic<msg::AutopilotStatus> topic_;
  Reader<msg::AutopilotStatus> reader_;
  std::vector<msg::AutopilotStatus> statuses_;
};

bool wait_log(ProcessHarness& h, pid_t pid, const std::string& what, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    if (h.log_of(pid).find(what) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return h.log_of(pid).find(what) != std::string::npos;
}

// Starts the PX4 stand-in (tests/support/px4_peer_main.cpp) for `duration_s` and waits until
// it is ready; -1 when it did not come up.
pid_t start_peer(ProcessHarness& h, std::uint32_t domain, const std::string& duration_s,
                 const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args{"--domain", std::to_string(domain), "--config", udp_config(), "--duration", duration_s};
  args.insert(args.end(), extra.begin(), extra.end());
  const pid_t peer = h.start_path(std::string(APACE_BINARY_DIR) + "/tests/px4_peer", "px4_peer", args);
  return wait_log(h, peer, "peer_ready", 5.0) ? peer : -1;
}

// Starts apace-setpoint with `link_yaml` as its setpoint.link section, and apace-vio, and
// waits for the link to report connected (into *connected). Returns apace-setpoint's PID
// (-1 when the link never connected).
pid_t start_linked_setpoint(ProcessHarness& h, std::uint32_t domain, const std::string& link_yaml,
                            StatusWatcher& status, msg::AutopilotStatus* connected) {
  const std::string cfg = h.write_config(domain, link_yaml);
  const std::vector<std::string> args{"--config", cfg, "--duration", "60"};
  const pid_t setpoint = h.start("apace-setpoint", args);
  h.start("apace-vio", args);
  const int i = status.wait_state(msg::AutopilotLinkState::kConnected, 15.0);
  if (i < 0) return -1;
  *connected = status.all()[static_cast<std::size_t>(i)];
  return setpoint;
}

// The first line of `text` containing `key` (empty when none).
std::string line_with(const std::string& text, const std::string& key) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line))
    if (line.find(key) != std::string::npos) return line;
  return "";
}
double json_number(const std::string& line, const std::string& field) {
  const std::regex re("\"" + field + "\":(-?[0-9.]+)");
  std::smatch m;
  return std::regex_search(line, m, re) ? std::stod(m[1]) : std::nan("");
}
std::vector<double> json_array(const std::string& line, const std::string& field) {
  const std::regex re("\"" + field + "\":\\[(-?[0-9.]+),(-?[0-9.]+),(-?[0-9.]+)\\]");
  std::smatch m;
  if (!std::regex_search(line, m, re)) return {};
  return {std::stod(m[1]), std::stod(m[2]), std::stod(m[3])};
}

TEST(SetpointLink, CyphalSetpointsReachTheAutopilotInNedAndLossIsDetected) {
  ProcessHarness h;
  const std::uint32_t domain = test_domain(21);
  const std::string iface = "unix:" + (h.dir() / "bus.sock").string();
  const pid_t bus = h.start("apace-can", {"bus", iface});
  ASSERT_TRUE(wait_log(h, bus, "bus_ready", 5.0)) << h.all_logs();
  const pid_t ap = h.start("apace-can", {"sim-autopilot", iface});
  ASSERT_TRUE(wait_log(h, ap, "autopilot_ready", 5.0)) << h.all_logs();

  Observer obs(domain, udp_config());
  StatusWatcher status(domain);
  msg::AutopilotStatus c{};
  const pid_t setpoint = start_linked_setpoint(h, domain,
                                               "  link:\n    kind: cyphal\n    status_rate_hz: 50\n"
                                               "    cyphal: {interface: " + iface + ", node_id: 42, "
                                               "autopilot_node_id: 1, subject_id: 1200, mtu: 64}\n",
                                               status, &c);
  // Connected: the setpoint process hears the autopilot's heartbeat.
  ASSERT_GT(setpoint, 0) << h.all_logs();
  EXPECT_EQ(c.link, static_cast<std::uint8_t>(msg::AutopilotLinkKind::kCyphal));
  EXPECT_FALSE(c.state_known);  // heartbeats carry no arming state
  ASSERT_TRUE(wait_log(h, ap, "first_setpoint", 10.0)) << h.all_logs();
  ASSERT_TRUE(obs.wait_for([&] { return obs.setpoints().size() > 50; }, 10.0)) << h.all_logs();

  // The autopilot decoded the setpoint the process published (idle at the simulated VIO's
  // start pose, ENU (-9, 0, 1.3) facing east) in NED: (0, -9, -1.3), yaw pi/2.
  const msg::Setpoint& enu = obs.setpoints().front();
  const dr::Vec3 ned = dr::enu_to_ned({enu.position_m[0], enu.position_m[1], enu.position_m[2]});
  const std::regex re(R"("position_ned_m":\[(-?[0-9.]+),(-?[0-9.]+),(-?[0-9.]+)\],"yaw_ned_rad":(-?[0-9.]+))");
  std::smatch m;
  const std::string ap_log = h.log_of(ap);
  ASSERT_TRUE(std::regex_search(ap_log, m, re)) << ap_log;
  EXPECT_NEAR(std::stod(m[1]), ned[0], 1e-3);
  EXPECT_NEAR(std::stod(m[2]), ned[1], 1e-3);
  EXPECT_NEAR(std::stod(m[3]), ned[2], 1e-3);
  EXPECT_NEAR(std::stod(m[1]), 0.0, 1e-3);
  EXPECT_NEAR(std::stod(m[2]), -9.0, 1e-3);
  EXPECT_NEAR(std::stod(m[3]), -1.3, 1e-3);
  EXPECT_NEAR(std::stod(m[4]), dr::yaw_enu_to_ned(enu.yaw_rad), 1e-3);
  EXPECT_NEAR(std::stod(m[4]), M_PI / 2, 1e-3);

  // Kill the autopilot without a word.
  std::this_thread::sleep_for(std::chrono::milliseconds(1200));
  const std::size_t before = status.all().size();
  const std::uint64_t killed_ns = monotonic_ns();
  h.stop(ap, SIGKILL, 2.0);
  obs.clear();
  const int stale = status.wait_state(msg::AutopilotLinkState::kStale, 5.0, before);
  const int lost = status.wait_state(msg::AutopilotLinkState::kLost, 6.0, before);
  ASSERT_GE(lost, 0) << h.all_logs();
  EXPECT_GE(stale, 0) << "stale before lost";
  EXPECT_LT(stale, lost);
  const double after_s = static_cast<double>(status.all()[static_cast<std::size_t>(lost)].header.stamp_ns - killed_ns) * 1e-9;
  RecordProperty("loss_detected_after_s", std::to_string(after_s));
  EXPECT_LE(after_s, 3.0) << "three heartbeat periods";
  EXPECT_GT(after_s, 0.5);
  EXPECT_TRUE(wait_log(h, setpoint, "autopilot link lost", 2.0)) << h.log_of(setpoint);

  // The setpoint loop runs on at rate (100 Hz) with the autopilot gone.
  obs.clear();
  obs.collect_for(1.0);
  RecordProperty("setpoints_in_1s_after_loss", std::to_string(obs.setpoints().size()));
  EXPECT_GT(obs.setpoints().size(), 80u);
  EXPECT_LT(obs.max_gap_s(), 0.25);
  EXPECT_TRUE(h.running(setpoint));
  EXPECT_EQ(h.stop(setpoint), 0) << h.log_of(setpoint);
}

// PX4 uXRCE-DDS backend: a separate Cyclone process (px4_peer) subscribes by PX4's topic names
// and sees our writers' type names, TrajectorySetpoint fields in NED with NaN jerk and PX4-clock
// timestamps, and OffboardControlMode faster than PX4's 2 Hz; its fake vehicle_status drives
// the link's reported state, and its exit is detected as loss.
TEST(SetpointLink, Px4TopicsTypesFieldsAndVehicleStatus) {
  ProcessHarness h;
  const std::uint32_t domain = test_domain(24);
  const pid_t peer = start_peer(h, domain, "8");
  ASSERT_GT(peer, 0) << h.all_logs();
  StatusWatcher status(domain);
  msg::AutopilotStatus c{};
  const pid_t setpoint = start_linked_setpoint(h, domain,
                                               "  link:\n    kind: px4\n    status_rate_hz: 50\n"
                                               "    px4: {offboard_rate_hz: 10, status_timeout_s: 0.5}\n",
                                               status, &c);
  ASSERT_GT(setpoint, 0) << h.all_logs();
  EXPECT_EQ(c.link, static_cast<std::uint8_t>(msg::AutopilotLinkKind::kPx4));
  EXPECT_TRUE(c.state_known);
  EXPECT_TRUE(c.armed);
  EXPECT_TRUE(c.offboard);
  EXPECT_FALSE(c.failsafe);
  EXPECT_EQ(c.px4_arming_state, 2);
  EXPECT_EQ(c.px4_nav_state, 14);
  EXPECT_GT(c.px4_status_timestamp_us, 0u);
  EXPECT_TRUE(wait_log(h, setpoint, "autopilot link connected", 2.0)) << h.log_of(setpoint);

  ASSERT_TRUE(wait_log(h, peer, "peer_done", 15.0)) << h.all_logs();
  const std::string out = h.log_of(peer);
  // Topic and type names as PX4's uxrce_dds_client and px4_msgs have them.
  EXPECT_NE(out.find(R"("topic":"rt/fmu/in/trajectory_setpoint","type":"px4_msgs::msg::dds_::TrajectorySetpoint_")"),
            std::string::npos) << out;
  EXPECT_NE(out.find(R"("topic":"rt/fmu/in/offboard_control_mode","type":"px4_msgs::msg::dds_::OffboardControlMode_")"),
            std::string::npos) << out;
  // Setpoint fields: idle at the simulated VIO's start pose, ENU (-9, 0, 1.3) facing east ->
  // NED (0, -9, -1.3), yaw pi/2, zero velocity and acceleration, jerk NaN (uncontrolled).
  const std::string later = line_with(out, "\"event\":\"trajectory_setpoint\",\"n\":100");
  ASSERT_FALSE(later.empty()) << out;
  const auto pos = json_array(later, "position");
  ASSERT_EQ(pos.size(), 3u) << later;
  EXPECT_NEAR(pos[0], 0.0, 1e-3);
  EXPECT_NEAR(pos[1], -9.0, 1e-3);
  EXPECT_NEAR(pos[2], -1.3, 1e-3);
  EXPECT_EQ(json_array(later, "velocity"), (std::vector<double>{0.0, 0.0, 0.0}));
  EXPECT_EQ(json_array(later, "acceleration"), (std::vector<double>{0.0, 0.0, 0.0}));
  EXPECT_NE(later.find("\"jerk_nan\":true"), std::string::npos) << later;
  EXPECT_NEAR(json_number(later, "yaw"), M_PI / 2, 1e-4);
  EXPECT_NEAR(json_number(later, "yawspeed"), 0.0, 1e-6);
  // Timestamps in the autopilot's clock (µs since its boot), estimated from vehicle_status.
  const double ts_error_us = json_number(later, "timestamp_error_us");
  RecordProperty("px4_timestamp_error_us", std::to_string(ts_error_us));
  EXPECT_GE(ts_error_us, -20'000.0) << later;
  EXPECT_LE(ts_error_us, 100'000.0) << later;
  // OffboardControlMode: position + velocity + acceleration, continuously above 2 Hz.
  const std::string mode = line_with(out, "\"event\":\"offboard_control_mode\"");
  EXPECT_NE(mode.find(R"("position":1,"velocity":1,"acceleration":1,"attitude":0,"body_rate":0,"thrust_and_torque":0,"direct_actuator":0)"),
            std::string::npos) << mode;
  const std::string done = line_with(out, "peer_done");
  RecordProperty("px4_max_offboard_gap_ms", std::to_string(json_number(done, "max_offboard_gap_ms")));
  EXPECT_GE(json_number(done, "offboard_modes"), 30.0) << done;  // 10 Hz over most of 8 s
  EXPECT_LT(json_number(done, "max_offboard_gap_ms"), 500.0) << done;
  EXPECT_GE(json_number(done, "setpoints"), 300.0) << done;

  // The peer is gone: vehicle_status stops, the link reports loss (2 x status_timeout_s).
  const std::size_t before = status.all().size();
  const int lost = status.wait_state(msg::AutopilotLinkState::kLost, 5.0, before);
  EXPECT_GE(lost, 0) << h.all_logs();
  EXPECT_TRUE(h.running(setpoint));
  EXPECT_EQ(h.stop(setpoint), 0) << h.log_of(setpoint);
}

// setpoint.link.px4.namespace and topic_suffix reach the wire: a peer on the namespaced,
// versioned names (as a newer PX4 with a client namespace has them) hears us and we hear it.
TEST(SetpointLink, Px4NamespaceAndSuffixEndToEnd) {
  ProcessHarness h;
  const std::uint32_t domain = test_domain(25);
  // The peer's lifetime has to cover apace-setpoint's and apace-vio's start-up: under qemu-user
  // at load 4-5 the link connected and sent OffboardControlMode for only the last 0.6 s of a
  // 4 s peer, and no setpoint at all (no odometry from the emulated apace-vio yet).
  const bool emulated = !std::string(APACE_TEST_EMULATOR).empty();
  const pid_t peer = start_peer(h, domain, emulated ? "12" : "4",
                                {"--namespace", "px4_1", "--suffix", "_v1", "--arming-state", "1", "--nav-state", "2"});
  ASSERT_GT(peer, 0) << h.all_logs();
  StatusWatcher status(domain);
  msg::AutopilotStatus c{};
  const pid_t setpoint = start_linked_setpoint(h, domain,
                                               "  link:\n    kind: px4\n    status_rate_hz: 50\n"
                                               "    px4: {namespace: px4_1, topic_suffix: _v1}\n",
                                               status, &c);
  ASSERT_GT(setpoint, 0) << h.all_logs();
  EXPECT_FALSE(c.armed);  // arming_state 1 (disarmed)
  EXPECT_FALSE(c.offboard);  // nav_state 2 (position control)
  EXPECT_EQ(c.px4_nav_state, 2);
  ASSERT_TRUE(wait_log(h, peer, "peer_done", emulated ? 20.0 : 10.0)) << h.all_logs();
  const std::string out = h.log_of(peer);
  EXPECT_NE(out.find(R"("topic":"rt/px4_1/fmu/in/trajectory_setpoint_v1","type":"px4_msgs::msg::dds_::TrajectorySetpoint_")"),
            std::string::npos) << out;
  EXPECT_GE(json_number(line_with(out, "peer_done"), "setpoints"), 100.0) << out;
  EXPECT_EQ(h.stop(setpoint), 0) << h.log_of(setpoint);
}

// Every field of a moving setpoint through the sink into PX4's TrajectorySetpoint: ENU -> NED
// for position, velocity and acceleration, yaw and yaw rate to NED, jerk NaN, µs timestamp
// (the local clock while no vehicle_status has given the autopilot's).
TEST(SetpointLink, Px4SetpointFieldsFromAMovingSetpoint) {
  auto p = must(Participant::create({test_domain(26), udp_config()}));
  auto link = std::make_unique<dr::Px4Link>();
  ASSERT_TRUE(link->configure(p, dr::Px4LinkConfig{}, 1000));
  const dr::Px4Link& px4 = *link;
  dr::LinkSetpointSink sink(std::move(link), msg::AutopilotLinkKind::kPx4);
  msg::Setpoint sp{};
  stamp(sp.header, msg::kFrameMapEnu, 1, 5'000'123'456ull);
  const double pos[3] = {1.0, 2.0, 3.0}, vel[3] = {0.5, -0.25, 0.1}, acc[3] = {-1.0, 0.2, 0.3};
  for (int d = 0; d < 3; ++d) {
    sp.position_m[d] = pos[d];
    sp.velocity_mps[d] = vel[d];
    sp.acceleration_mps2[d] = acc[d];
  }
  sp.yaw_rad = 0.3;         // from east towards north
  sp.yaw_rate_radps = 0.2;  // counter-clockwise seen from above
  ASSERT_TRUE(sink.send(sp, 5'000'200'000ull));
  const dr::px4::TrajectorySetpoint& m = px4.last_sent();
  EXPECT_EQ(m.timestamp, 5'000'123u);
  EXPECT_FLOAT_EQ(m.position[0], 2.0f);
  EXPECT_FLOAT_EQ(m.position[1], 1.0f);
  EXPECT_FLOAT_EQ(m.position[2], -3.0f);
  EXPECT_FLOAT_EQ(m.velocity[0], -0.25f);
  EXPECT_FLOAT_EQ(m.velocity[1], 0.5f);
  EXPECT_FLOAT_EQ(m.velocity[2], -0.1f);
  EXPECT_FLOAT_EQ(m.acceleration[0], 0.2f);
  EXPECT_FLOAT_EQ(m.acceleration[1], -1.0f);
  EXPECT_FLOAT_EQ(m.acceleration[2], -0.3f);
  for (float j : m.jerk) EXPECT_TRUE(std::isnan(j));
  EXPECT_NEAR(m.yaw, M_PI / 2 - 0.3, 1e-6);
  EXPECT_FLOAT_EQ(m.yawspeed, -0.2f);
  msg::AutopilotStatus st{};
  sink.status(5'000'300'000ull, st);
  EXPECT_EQ(st.setpoints_sent, 1u);
  EXPECT_EQ(st.link_state, static_cast<std::uint8_t>(msg::AutopilotLinkState::kWaiting));
  EXPECT_EQ(st.heard_age_ns, -1);
  EXPECT_EQ(st.last_heard_ns, 0u);
}

TEST(SetpointLink, Px4TopicNamesTakeNamespaceAndVersionSuffix) {
  EXPECT_EQ(dr::px4::topic_name("", "in", "trajectory_setpoint", ""), "rt/fmu/in/trajectory_setpoint");
  EXPECT_EQ(dr::px4::topic_name("px4_1", "out", "vehicle_status", "_v1"), "rt/px4_1/fmu/out/vehicle_status_v1");
  EXPECT_STREQ(MessageTraits<dr::px4::TrajectorySetpoint>::descriptor()->m_typename,
               "px4_msgs::msg::dds_::TrajectorySetpoint_");
  EXPECT_STREQ(MessageTraits<dr::px4::VehicleStatus>::descriptor()->m_typename, "px4_msgs::msg::dds_::VehicleStatus_");
  EXPECT_EQ(qos_spec(MessageTraits<dr::px4::TrajectorySetpoint>::kQos).reliable, false);
  EXPECT_EQ(qos_spec(MessageTraits<dr::px4::TrajectorySetpoint>::kQos).transient_local, false);
  EXPECT_EQ(qos_spec(MessageTraits<dr::px4::VehicleStatus>::kQos).reliable, false);
  EXPECT_EQ(qos_spec(MessageTraits<dr::px4::VehicleStatus>::kQos).transient_local, true);
}


// The setpoint loop's steady state with a link: DDS take, generator, DDS publish, link poll /
// send and the autopilot status write; returns the allocations counted over 300 iterations.
struct AllocRun {
  std::size_t allocations = 0;       // all of them (malloc counted outside sanitizer builds)
  std::size_t dds_writes = 0;        // the loop's own writes, and what Cyclone's copy path allocated in them
  std::size_t dds_write_allocations = 0;
  std::size_t link_allocations = 0;  // inside the link's poll, send and status
  std::uint64_t handed = 0;
  msg::AutopilotStatus last{};
};
AllocRun run_loop_with_link(const Participant& p, SetpointSink& sink) {
  AllocRun out;
  auto odom_topic = must(Topic<msg::Odometry>::create(p));
  auto sp_topic = must(Topic<msg::Setpoint>::create(p));
  auto ap_topic = must(Topic<msg::AutopilotStatus>::create(p));
  auto odom_w = must(Writer<msg::Odometry>::create(p, odom_topic));
  auto odom_r = must(Reader<msg::Odometry>::create(p, odom_topic));
  auto sp_w = must(Writer<msg::Setpoint>::create(p, sp_topic));
  auto ap_w = must(Writer<msg::AutopilotStatus>::create(p, ap_topic));
  guidance::SetpointGenerator gen(guidance::SetpointLimits{});
  guidance::Setpoint next{};
  msg::Odometry odom{}, odom_in{};
  odom.orientation_xyzw[3] = 1.0;
  msg::Setpoint sp{};
  ReceiveCounters rx;
  std::uint64_t seq = 0;
  auto write = [&](auto&& f) noexcept {
    ++out.dds_writes;
    apace::testing::count_into(out.dds_write_allocations, f);
  };
  auto link = [&](auto&& f) noexcept { apace::testing::count_into(out.link_allocations, f); };
  auto iteration = [&](std::uint64_t now) noexcept {
    stamp(odom.header, msg::kFrameMapEnu, ++seq, now);
    write([&] { (void)odom_w.write(odom); });
    if (auto r = take_latest_valid(odom_r, odom_in, rx); r && *r) gen.set_vehicle_state(vehicle_state_of(odom_in));
    link([&] { sink.poll(now); });
    if (gen.step(now, next)) {
      to_message(next, seq, now, sp);
      write([&] { (void)sp_w.publish([&](msg::Setpoint& o) noexcept { o = sp; }); });
      link([&] { out.handed += sink.send(sp, now) ? 1 : 0; });
    }
    link([&] { sink.status(now, out.last); });
    stamp(out.last.header, msg::kFrameMapEnu, seq, now);
    write([&] { (void)ap_w.write(out.last); });
  };
  std::atomic<bool> stop{false};
  PeriodicLoop warm(2'000'000);
  EXPECT_TRUE(warm.run(iteration, stop, 250));  // start-up: caches, the autopilot heard
  out.handed = 0;
  out.dds_writes = out.dds_write_allocations = out.link_allocations = 0;
  PeriodicLoop loop(2'000'000);  // 500 Hz: short, and the bus hub keeps up
  apace::testing::AllocationCounter counter;
  EXPECT_TRUE(loop.run(iteration, stop, 300));
  out.allocations = counter.count();
  // The loop's own code allocates nothing; Cyclone's copy-path write mallocs its serialized
  // sample (see rt_alloc_test), at most twice per write.
  EXPECT_EQ(out.allocations - out.dds_write_allocations - out.link_allocations, 0u);
  EXPECT_LE(out.dds_write_allocations, 2 * out.dds_writes);
  std::printf("setpoint loop with a link: %zu allocations in the link, %zu in %zu copy-path writes of the loop\n",
              out.link_allocations, out.dds_write_allocations, out.dds_writes);
  return out;
}

TEST(SetpointLink, LoopWithCyphalLinkAllocatesNothing) {
  ProcessHarness h;
  const std::string iface = "unix:" + (h.dir() / "bus.sock").string();
  const pid_t bus = h.start("apace-can", {"bus", iface});
  ASSERT_TRUE(wait_log(h, bus, "bus_ready", 5.0)) << h.all_logs();
  const pid_t ap = h.start("apace-can", {"sim-autopilot", iface});
  ASSERT_TRUE(wait_log(h, ap, "autopilot_ready", 5.0)) << h.all_logs();
  auto p = must(Participant::create({test_domain(22), udp_config()}));
  LinkSettings ls;
  ls.kind = "cyphal";
  ls.cyphal.interface = iface;
  auto sink = dr::make_setpoint_sink(ls, p);
  ASSERT_TRUE(sink) << sink.error().message;
  const AllocRun r = run_loop_with_link(p, **sink);
  EXPECT_EQ(r.link_allocations, 0u) << "the Cyphal link (socket I/O only)";
  EXPECT_GE(r.handed, 290u);
  EXPECT_EQ(r.last.link, static_cast<std::uint8_t>(msg::AutopilotLinkKind::kCyphal));
  EXPECT_EQ(r.last.link_state, static_cast<std::uint8_t>(msg::AutopilotLinkState::kConnected)) << h.all_logs();
}

TEST(SetpointLink, LoopWithPx4LinkAllocatesNothing) {
  ProcessHarness h;
  const std::uint32_t domain = test_domain(23);
  const pid_t peer = start_peer(h, domain, "20");
  ASSERT_GT(peer, 0) << h.all_logs();
  auto p = must(Participant::create({domain, udp_config()}));
  LinkSettings ls;
  ls.kind = "px4";
  auto sink = dr::make_setpoint_sink(ls, p);
  ASSERT_TRUE(sink) << sink.error().message;
  const AllocRun r = run_loop_with_link(p, **sink);
  // The PX4 link's own code allocates nothing; its DDS writes take Cyclone's copy path, whose
  // small samples (under 256 bytes) come from ddsc's pool: 9 allocations in 300 setpoints
  // measured; at most one per setpoint allowed.
  EXPECT_LE(r.link_allocations, r.handed);
  EXPECT_GE(r.handed, 290u);
  EXPECT_EQ(r.last.link, static_cast<std::uint8_t>(msg::AutopilotLinkKind::kPx4));
  EXPECT_EQ(r.last.link_state, static_cast<std::uint8_t>(msg::AutopilotLinkState::kConnected)) << h.all_logs();
  EXPECT_TRUE(r.last.armed);
  EXPECT_TRUE(r.last.time_offset_valid);
  // The peer's fake vehicle_odometry (NED (1, 2, -3), identity attitude) reached the link.
  const auto* link_sink = dynamic_cast<const dr::LinkSetpointSink*>(sink->get());
  ASSERT_NE(link_sink, nullptr);
  const dr::VehicleOdometryNed& o = link_sink->link().autopilot().odometry;
  ASSERT_TRUE(o.known);
  EXPECT_FLOAT_EQ(o.position_ned_m[0], 1.0f);
  EXPECT_FLOAT_EQ(o.position_ned_m[1], 2.0f);
  EXPECT_FLOAT_EQ(o.position_ned_m[2], -3.0f);
  EXPECT_FLOAT_EQ(o.q_frd_to_ned_wxyz[0], 1.0f);
  EXPECT_GT(o.timestamp_us, 0u);
}

}  // namespace
}  // namespace apace::rt::testing

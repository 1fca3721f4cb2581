// rt/ runtime pieces: syscall wrapper, latency histogram, schedule table, RouDi probe and
// transport choice, process configuration.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <pthread.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "apace/rt/histogram.hpp"
#include "apace/rt/launcher.hpp"
#include "apace/rt/process_config.hpp"
#include "apace/rt/schedule.hpp"
#include "apace/rt/shm_probe.hpp"
#include "apace/rt/syscall.hpp"

namespace apace::rt {
namespace {

TEST(RtSyscall, RetriesEintrAndReportsErrno) {
  int calls = 0;
  auto r = sys_call("fake", [&] {
    ++calls;
    if (calls < 3) {
      errno = EINTR;
      return -1;
    }
    return 42;
  });
  ASSERT_TRUE(r);
  EXPECT_EQ(*r, 42);
  EXPECT_EQ(calls, 3);

  auto e = sys_call("close", [] { return ::close(-1); });
  ASSERT_FALSE(e);
  EXPECT_EQ(e.error().err, EBADF);
  EXPECT_EQ(e.error().text(), "close: Bad file descriptor");

  int rc_calls = 0;
  auto rc = sys_call_rc("fake_rc", [&] { return ++rc_calls < 2 ? EINTR : EPERM; });
  ASSERT_FALSE(rc);
  EXPECT_EQ(rc.error().err, EPERM);
  EXPECT_EQ(rc_calls, 2);
  EXPECT_EQ(rc.error().text(), "fake_rc: Operation not permitted");
}

TEST(RtHistogram, BucketEdgesAndQuantiles) {
  EXPECT_EQ(LatencyHistogram::bucket_of(0), 0);
  EXPECT_EQ(LatencyHistogram::bucket_of(999), 0);
  EXPECT_EQ(LatencyHistogram::bucket_of(1000), 1);   // [1, 2) us
  EXPECT_EQ(LatencyHistogram::bucket_of(1999), 1);
  EXPECT_EQ(LatencyHistogram::bucket_of(2000), 2);   // [2, 4) us
  EXPECT_EQ(LatencyHistogram::bucket_of(50'000), 6);  // 50 us in [32, 64)
  EXPECT_EQ(LatencyHistogram::bucket_of(INT64_MAX), LatencyHistogram::kBuckets - 1);
  for (int i = 1; i < LatencyHistogram::kBuckets - 1; ++i) {
    EXPECT_EQ(LatencyHistogram::bucket_of(LatencyHistogram::bucket_lower_ns(i)), i);
    EXPECT_EQ(LatencyHistogram::bucket_of(LatencyHistogram::bucket_upper_ns(i) - 1), i);
  }

  LatencyHistogram h;
  EXPECT_EQ(h.quantile_upper_ns(0.5), 0);
  for (int i = 0; i < 99; ++i) h.record(10'000);  // 10 us -> [8, 16) us
  h.record(3'000'000);                            // one 3 ms outlier
  h.record(-5);                                   // early wake-up: counted as 0
  EXPECT_EQ(h.count(), 101u);
  EXPECT_EQ(h.max_ns(), 3'000'000);
  EXPECT_EQ(h.min_ns(), 0);
  EXPECT_EQ(h.quantile_upper_ns(0.5), 16'000);
  EXPECT_EQ(h.quantile_upper_ns(1.0), 3'000'000);  // max is exact
  const std::string json = h.to_json();
  EXPECT_NE(json.find("\"count\":101"), std::string::npos) << json;
  EXPECT_NE(json.find("\"p50_upper_ns\":16000"), std::string::npos) << json;
}

TEST(RtSchedule, ParsesTheShippedTable) {
  auto s = load_schedule(std::string(APACE_SOURCE_DIR) + "/config/schedule.yaml");
  ASSERT_TRUE(s) << s.error().message;
  const ThreadSchedule* sp = s->find("apace-setpoint", "loop");
  ASSERT_NE(sp, nullptr);
  EXPECT_DOUBLE_EQ(sp->period_s, 0.01);
  EXPECT_GT(sp->priority, 0);
  EXPECT_NE(s->find("apace-planner", "plan"), nullptr);
  EXPECT_EQ(s->find("apace-planner", "nope"), nullptr);
}

TEST(RtSchedule, StrictErrorsNameTheKey) {
  auto unknown = parse_schedule("version: 1\nthreads:\n  - {process: a, thread: b, priority: 1, cpu: 0, prio: 3}\n", "s.yaml");
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.error().message.find("threads[0]"), std::string::npos) << unknown.error().message;
  EXPECT_NE(unknown.error().message.find("prio"), std::string::npos) << unknown.error().message;
  auto range = parse_schedule("version: 1\nthreads:\n  - {process: a, thread: b, priority: 99, cpu: 0}\n", "s.yaml");
  ASSERT_FALSE(range);
  EXPECT_NE(range.error().message.find("threads[0].priority"), std::string::npos) << range.error().message;
  auto dup = parse_schedule(
      "version: 1\nthreads:\n  - {process: a, thread: b, priority: 1, cpu: 0}\n  - {process: a, thread: b, priority: 2, cpu: 0}\n",
      "s.yaml");
  ASSERT_FALSE(dup);
  EXPECT_NE(dup.error().message.find("duplicate"), std::string::npos) << dup.error().message;
}

TEST(RtSchedule, ApplyReportsEachSetting) {
  Schedule s;
  s.lock_memory = false;
  s.prefault_stack_kib = 64;
  cpu_set_t mine;
  CPU_ZERO(&mine);
  ASSERT_EQ(pthread_getaffinity_np(pthread_self(), sizeof mine, &mine), 0);
  int first = 0;
  while (!CPU_ISSET(first, &mine)) ++first;
  ThreadSchedule t{"p", "t", 0.01, 0, first};  // SCHED_OTHER, a CPU this process may use
  const ScheduleReport r = apply_schedule(s, t);
  EXPECT_TRUE(r.refused.empty()) << r.refused.front();
  ASSERT_EQ(r.applied.size(), 2u);
  EXPECT_EQ(r.applied[1], "cpu " + std::to_string(first));
  // A CPU that does not exist is refused with the errno text, and the rest still applies.
  ThreadSchedule bad{"p", "t", 0.01, 0, 1023};
  const ScheduleReport rb = apply_schedule(s, bad);
  ASSERT_EQ(rb.refused.size(), 1u);
  EXPECT_NE(rb.refused[0].find("CPU affinity 1023: pthread_setaffinity_np: Invalid argument"), std::string::npos)
      << rb.refused[0];
  pthread_setaffinity_np(pthread_self(), sizeof mine, &mine);
}

TEST(RtShmProbe, AbsentStaleAndRunningRoudi) {
  const auto dir = std::filesystem::temp_directory_path() / ("apace_probe_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::string sock = (dir / "roudi").string(), mgmt = (dir / "iceoryx_mgmt").string();
  RoudiProbe p = probe_roudi(sock, mgmt);
  EXPECT_FALSE(p.running);
  EXPECT_NE(p.detail.find("no RouDi socket"), std::string::npos) << p.detail;

  // A bound datagram socket stands in for RouDi's.
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, sock.c_str(), sizeof(addr.sun_path) - 1);
  ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr), 0);
  p = probe_roudi(sock, mgmt);
  EXPECT_FALSE(p.running);  // no management segment yet
  std::ofstream(mgmt) << "x";
  p = probe_roudi(sock, mgmt);
  EXPECT_TRUE(p.running) << p.detail;
  EXPECT_TRUE(p.same_user);
  ::close(fd);
  // Socket file left behind by a dead RouDi: refuses connections.
  p = probe_roudi(sock, mgmt);
  EXPECT_FALSE(p.running);
  EXPECT_NE(p.detail.find("does not accept connections"), std::string::npos) << p.detail;
  std::filesystem::remove_all(dir);

  const TransportChoice udp = choose_transport(false, "u.xml", "s.xml", RoudiProbe{});
  EXPECT_FALSE(udp.shared_memory);
  EXPECT_EQ(udp.config_file, "u.xml");
  EXPECT_TRUE(udp.warning.empty());
  const TransportChoice fallback = choose_transport(true, "u.xml", "s.xml", RoudiProbe{false, false, "no RouDi socket"});
  EXPECT_FALSE(fallback.shared_memory);
  EXPECT_EQ(fallback.config_file, "u.xml");
  EXPECT_NE(fallback.warning.find("using UDP"), std::string::npos);
  const TransportChoice other_user = choose_transport(true, "u.xml", "s.xml", RoudiProbe{true, false, "uid 5"});
  EXPECT_FALSE(other_user.shared_memory);
  const TransportChoice shm = choose_transport(true, "u.xml", "s.xml", RoudiProbe{true, true, ""});
  EXPECT_TRUE(shm.shared_memory);
  EXPECT_EQ(shm.config_file, "s.xml");
}

TEST(RtProcessConfig, ShippedConfigParsesAndResolvesPaths) {
  auto c = load_process_config(std::string(APACE_SOURCE_DIR) + "/config/rt.yaml");
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_TRUE(std::filesystem::exists(c->scenario)) << c->scenario;
  EXPECT_TRUE(std::filesystem::exists(c->dds.udp_config)) << c->dds.udp_config;
  EXPECT_TRUE(std::filesystem::exists(c->dds.shm_config)) << c->dds.shm_config;
  EXPECT_TRUE(std::filesystem::exists(c->schedule)) << c->schedule;
  EXPECT_DOUBLE_EQ(c->setpoint.rate_hz, 100.0);
  EXPECT_EQ(c->vio.source, "simulated");
}

// vio (sources, calibration), sim, flight and launch sections.
TEST(RtProcessConfig, VioSimFlightAndLaunchSections) {
  const std::string base = "version: 1\nscenario: s.yaml\ndds: {udp_config: u.xml, shm_config: s.xml}\n";
  auto d = parse_process_config(base, "rt.yaml", "/cfg");
  ASSERT_TRUE(d) << d.error().message;
  EXPECT_EQ(d->vio.calibration, "/cfg/camera_calibration.yaml");
  EXPECT_EQ(d->flight.autopilot_link, "none");
  EXPECT_FALSE(d->launch.sim);
  auto c = parse_process_config(base + "vio: {source: directory, directory: rec, calibration: cal.yaml}\n"
                                       "sim: {camera_rate_hz: 15, seed: 4}\nlaunch: {sim: true}\n"
                                       "flight: {estimator_timeout_s: 0.3, estimator_land_after_s: 5}\n",
                                "rt.yaml", "/cfg");
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->vio.source, "directory");
  EXPECT_EQ(c->vio.directory, "/cfg/rec");
  EXPECT_EQ(c->vio.calibration, "/cfg/cal.yaml");
  EXPECT_DOUBLE_EQ(c->sim.camera_rate_hz, 15.0);
  EXPECT_EQ(c->sim.seed, 4u);
  EXPECT_TRUE(c->launch.sim);
  EXPECT_DOUBLE_EQ(c->flight.estimator_timeout_s, 0.3);
  EXPECT_DOUBLE_EQ(c->flight.estimator_land_after_s, 5.0);
  for (const char* src : {"camera_topic", "v4l2", "simulated"})
    EXPECT_TRUE(parse_process_config(base + "vio: {source: " + src + "}\n", "rt.yaml", "")) << src;
  EXPECT_EQ(d->vio.window, VioWindowSettings{});
  auto win = parse_process_config(base + "vio: {window: {keyframes: 10, max_iterations: 4, marginalize: true}}\n", "rt.yaml", "");
  ASSERT_TRUE(win) << win.error().message;
  EXPECT_EQ(win->vio.window.keyframes, 10);
  EXPECT_EQ(win->vio.window.max_iterations, 4);
  EXPECT_EQ(win->vio.window.keyframe_interval, 4);
  EXPECT_TRUE(win->vio.window.marginalize);
  for (const char* bad : {"{keyframes: 1}", "{max_iterations: 0}", "{keyframe_interval: 0}", "{window_size: 8}"}) {
    auto e = parse_process_config(base + "vio: {window: " + bad + "}\n", "rt.yaml", "");
    ASSERT_FALSE(e) << bad;
    EXPECT_NE(e.error().message.find("vio.window"), std::string::npos) << e.error().message;
  }
  EXPECT_EQ(d->vio.relocalization, VioRelocalizationSettings{});
  auto reloc = parse_process_config(base + "vio: {relocalization: {max_s: 0, window_landmarks: false}}\n", "rt.yaml", "");
  ASSERT_TRUE(reloc) << reloc.error().message;
  EXPECT_EQ(reloc->vio.relocalization.max_s, 0.0);
  EXPECT_FALSE(reloc->vio.relocalization.window_landmarks);
  for (const char* bad : {"{max_s: 5.5}", "{max_s: -1}", "{window_landmarks: 2}", "{window: true}"}) {
    auto e = parse_process_config(base + "vio: {relocalization: " + bad + "}\n", "rt.yaml", "");
    ASSERT_FALSE(e) << bad;
    EXPECT_NE(e.error().message.find("vio.relocalization"), std::string::npos) << e.error().message;
  }
  EXPECT_EQ(d->vio.opencv_threads, 1);
  auto threads = parse_process_config(base + "vio: {opencv_threads: 65}\n", "rt.yaml", "");
  ASSERT_FALSE(threads);
  EXPECT_NE(threads.error().message.find("vio.opencv_threads"), std::string::npos) << threads.error().message;
  // vio.imu: off by default; on needs the gyro and the window's back end; a wrong value or
  // a missing prerequisite names the key.
  EXPECT_EQ(d->vio.imu, "off");
  auto imu_on = parse_process_config(base + "vio: {imu: on}\n", "rt.yaml", "");
  ASSERT_TRUE(imu_on) << imu_on.error().message;
  EXPECT_EQ(imu_on->vio.imu, "on");
  for (const char* bad : {"{imu: fused}", "{imu: on, gyro: false}", "{imu: on, estimator: prior}"}) {
    auto e = parse_process_config(base + "vio: " + bad + "\n", "rt.yaml", "");
    ASSERT_FALSE(e) << bad;
    EXPECT_NE(e.error().message.find("vio.imu"), std::string::npos) << e.error().message;
  }
  auto no_dir = parse_process_config(base + "vio: {source: directory}\n", "rt.yaml", "");
  ASSERT_FALSE(no_dir);
  EXPECT_NE(no_dir.error().message.find("vio.directory"), std::string::npos) << no_dir.error().message;
  auto sim_key = parse_process_config(base + "sim: {camera_hz: 10}\n", "rt.yaml", "");
  ASSERT_FALSE(sim_key);
  EXPECT_NE(sim_key.error().message.find("camera_hz"), std::string::npos) << sim_key.error().message;
  auto hil = load_process_config(std::string(APACE_SOURCE_DIR) + "/config/rt-hil.yaml");
  ASSERT_TRUE(hil) << hil.error().message;
  EXPECT_TRUE(hil->launch.sim);
  EXPECT_EQ(hil->vio.source, "camera_topic");
  auto hil_imu = load_process_config(std::string(APACE_SOURCE_DIR) + "/config/rt-hil-imu.yaml");
  ASSERT_TRUE(hil_imu) << hil_imu.error().message;
  EXPECT_EQ(hil_imu->vio.imu, "on");
  EXPECT_EQ(hil_imu->scenario, hil->scenario);
  EXPECT_TRUE(std::filesystem::exists(hil->vio.calibration)) << hil->vio.calibration;
  // The simulated autopilot on Cyphal needs the link it joins; the bus is a unix: path.
  EXPECT_EQ(d->sim.setpoint_input, "dds");
  EXPECT_TRUE(d->launch.cyphal_bus.empty());
  auto cy = parse_process_config(base + "sim: {setpoint_input: cyphal}\nlaunch: {cyphal_bus: unix:/tmp/b}\n"
                                        "setpoint: {link: {kind: cyphal, cyphal: {interface: unix:/tmp/b}}}\n",
                                 "rt.yaml", "");
  ASSERT_TRUE(cy) << cy.error().message;
  EXPECT_EQ(cy->sim.setpoint_input, "cyphal");
  EXPECT_EQ(cy->launch.cyphal_bus, "unix:/tmp/b");
  auto no_link = parse_process_config(base + "sim: {setpoint_input: cyphal}\n", "rt.yaml", "");
  ASSERT_FALSE(no_link);
  EXPECT_NE(no_link.error().message.find("sim.setpoint_input"), std::string::npos) << no_link.error().message;
  auto bad_input = parse_process_config(base + "sim: {setpoint_input: can}\n", "rt.yaml", "");
  ASSERT_FALSE(bad_input);
  EXPECT_NE(bad_input.error().message.find("sim.setpoint_input"), std::string::npos) << bad_input.error().message;
  auto bad_bus = parse_process_config(base + "launch: {cyphal_bus: can0}\n", "rt.yaml", "");
  ASSERT_FALSE(bad_bus);
  EXPECT_NE(bad_bus.error().message.find("launch.cyphal_bus"), std::string::npos) << bad_bus.error().message;
  auto link = parse_process_config(base + "flight: {autopilot_link: mavlink}\n", "rt.yaml", "");
  ASSERT_FALSE(link);
  EXPECT_NE(link.error().message.find("flight.autopilot_link"), std::string::npos) << link.error().message;
}

TEST(RtProcessConfig, StrictErrorsNameTheKey) {
  const std::string base = "version: 1\nscenario: s.yaml\ndds: {udp_config: u.xml, shm_config: s.xml}\n";
  ASSERT_TRUE(parse_process_config(base, "rt.yaml", "/cfg"));
  EXPECT_EQ(parse_process_config(base, "rt.yaml", "/cfg")->scenario, "/cfg/s.yaml");
  auto unknown = parse_process_config(base + "setpoint: {rate_hz: 50, max_jmp_m: 1}\n", "rt.yaml", "");
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.error().message.find("max_jmp_m"), std::string::npos) << unknown.error().message;
  auto range = parse_process_config(base + "setpoint: {rate_hz: 5000}\n", "rt.yaml", "");
  ASSERT_FALSE(range);
  EXPECT_NE(range.error().message.find("setpoint.rate_hz"), std::string::npos) << range.error().message;
  auto source = parse_process_config(base + "vio: {source: camera}\n", "rt.yaml", "");
  ASSERT_FALSE(source);
  EXPECT_NE(source.error().message.find("vio.source"), std::string::npos) << source.error().message;
  auto ages = parse_process_config(base + "planner: {replan_period_s: 1.0}\nsetpoint: {max_trajectory_age_s: 0.5}\n",
                                   "rt.yaml", "");
  ASSERT_FALSE(ages);
  EXPECT_NE(ages.error().message.find("setpoint.max_trajectory_age_s"), std::string::npos) << ages.error().message;
}

// The setpoint rejoin keys and the joint rule with the planner's restart from the odometry.
TEST(RtProcessConfig, RejoinKeysAndTheirConsistency) {
  const std::string base = "version: 1\nscenario: s.yaml\ndds: {udp_config: u.xml, shm_config: s.xml}\n";
  auto d = parse_process_config(base, "rt.yaml", "");
  ASSERT_TRUE(d) << d.error().message;
  EXPECT_DOUBLE_EQ(d->setpoint.rejoin_speed_mps, 1.0);
  EXPECT_DOUBLE_EQ(d->setpoint.max_rejoin_distance_m, 1.5);
  auto c = parse_process_config(base + "planner: {max_start_deviation_m: 0.8}\n"
                                       "setpoint: {rejoin_speed_mps: 0.5, max_rejoin_distance_m: 2.0}\n",
                                "rt.yaml", "");
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_DOUBLE_EQ(c->setpoint.rejoin_speed_mps, 0.5);
  EXPECT_DOUBLE_EQ(c->setpoint.max_rejoin_distance_m, 2.0);
  EXPECT_DOUBLE_EQ(c->planner.max_start_deviation_m, 0.8);
  const auto error_of = [&](const std::string& extra) {
    auto r = parse_process_config(base + extra, "rt.yaml", "");
    return r ? std::string("accepted") : r.error().message;
  };
  const std::string unknown = error_of("setpoint: {rejoin_speed: 1}\n");
  EXPECT_NE(unknown.find("rejoin_speed"), std::string::npos) << unknown;
  for (const char* bad : {"setpoint: {rejoin_speed_mps: 0}\n", "setpoint: {rejoin_speed_mps: 9}\n"}) {
    const std::string e = error_of(bad);
    EXPECT_NE(e.find("setpoint.rejoin_speed_mps"), std::string::npos) << e;
  }
  for (const char* bad : {"setpoint: {hold_deceleration_mps2: 0}\n", "setpoint: {hold_deceleration_mps2: 25}\n"}) {
    const std::string e = error_of(bad);
    EXPECT_NE(e.find("setpoint.hold_deceleration_mps2"), std::string::npos) << e;
  }
  auto braking = parse_process_config(base + "setpoint: {hold_deceleration_mps2: 1.5}\n", "rt.yaml", "");
  ASSERT_TRUE(braking) << braking.error().message;
  EXPECT_DOUBLE_EQ(braking->setpoint.hold_deceleration_mps2, 1.5);
  EXPECT_DOUBLE_EQ(d->setpoint.hold_deceleration_mps2, 3.0);
  const std::string far = error_of("setpoint: {max_rejoin_distance_m: 6}\n");
  EXPECT_NE(far.find("setpoint.max_rejoin_distance_m"), std::string::npos) << far;
  // A restart from the odometry the rejoin could not reach.
  const std::string joint = error_of("planner: {max_start_deviation_m: 1.5}\nsetpoint: {max_rejoin_distance_m: 1.5}\n");
  EXPECT_NE(joint.find("planner.max_start_deviation_m"), std::string::npos) << joint;
  EXPECT_NE(joint.find("setpoint.max_rejoin_distance_m"), std::string::npos) << joint;
  const std::string jump = error_of("planner: {max_start_deviation_m: 0.1}\nsetpoint: {max_jump_m: 1.0, max_rejoin_distance_m: 0.8}\n");
  EXPECT_NE(jump.find("setpoint.max_jump_m"), std::string::npos) << jump;
  EXPECT_NE(jump.find("setpoint.max_rejoin_distance_m"), std::string::npos) << jump;
  // One closing step (2 m/s at 2 Hz: 1 m) larger than max_jump_m.
  const std::string step = error_of("setpoint: {rate_hz: 2, rejoin_speed_mps: 2.0}\n");
  EXPECT_NE(step.find("setpoint.rejoin_speed_mps"), std::string::npos) << step;
  EXPECT_NE(step.find("setpoint.max_jump_m"), std::string::npos) << step;
  for (const char* shipped : {"rt.yaml", "rt-hil.yaml", "rt-hil-imu.yaml", "rt-deploy.yaml"}) {
    auto s = load_process_config(std::string(APACE_SOURCE_DIR) + "/config/" + shipped);
    ASSERT_TRUE(s) << shipped << ": " << s.error().message;
    EXPECT_LT(s->planner.max_start_deviation_m, s->setpoint.max_rejoin_distance_m) << shipped;
  }
}

// clock: monotonic by default; lockstep parses; a wrong source or timeout names the key.
TEST(RtProcessConfig, ClockSection) {
  const std::string base = "version: 1\nscenario: s.yaml\ndds: {udp_config: u.xml, shm_config: s.xml}\n";
  auto d = parse_process_config(base, "rt.yaml", "");
  ASSERT_TRUE(d) << d.error().message;
  EXPECT_EQ(d->clock.source, "monotonic");
  auto l = parse_process_config(base + "clock: {source: lockstep, timeout_s: 5}\n", "rt.yaml", "");
  ASSERT_TRUE(l) << l.error().message;
  EXPECT_EQ(l->clock.source, "lockstep");
  EXPECT_DOUBLE_EQ(l->clock.timeout_s, 5.0);
  auto bad = parse_process_config(base + "clock: {source: realtime}\n", "rt.yaml", "");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("clock.source"), std::string::npos) << bad.error().message;
  auto range = parse_process_config(base + "clock: {timeout_s: 0}\n", "rt.yaml", "");
  ASSERT_FALSE(range);
  EXPECT_NE(range.error().message.find("clock.timeout_s"), std::string::npos) << range.error().message;
  auto shipped = load_process_config(std::string(APACE_SOURCE_DIR) + "/config/rt.yaml");
  ASSERT_TRUE(shipped) << shipped.error().message;
  EXPECT_EQ(shipped->clock.source, "monotonic");
}

// setpoint.link: the shipped default is none; each backend's keys parse and are checked.
TEST(RtProcessConfig, SetpointLinkSection) {
  const std::string base = "version: 1\nscenario: s.yaml\ndds: {udp_config: u.xml, shm_config: s.xml}\n";
  auto shipped = load_process_config(std::string(APACE_SOURCE_DIR) + "/config/rt.yaml");
  ASSERT_TRUE(shipped) << shipped.error().message;
  EXPECT_EQ(shipped->setpoint.link.kind, "none");
  EXPECT_EQ(shipped->setpoint.link.cyphal.subject_id, 1200);
  EXPECT_EQ(shipped->setpoint.link.px4.topic_suffix, "");

  auto cy = parse_process_config(base + "setpoint:\n  link:\n    kind: cyphal\n    status_rate_hz: 20\n"
                                        "    cyphal: {interface: unix:/tmp/bus, node_id: 10, autopilot_node_id: 3, "
                                        "subject_id: 1300, mtu: 8}\n",
                                 "rt.yaml", "");
  ASSERT_TRUE(cy) << cy.error().message;
  EXPECT_EQ(cy->setpoint.link.kind, "cyphal");
  EXPECT_DOUBLE_EQ(cy->setpoint.link.status_rate_hz, 20.0);
  EXPECT_EQ(cy->setpoint.link.cyphal.interface, "unix:/tmp/bus");
  EXPECT_EQ(cy->setpoint.link.cyphal.node_id, 10);
  EXPECT_EQ(cy->setpoint.link.cyphal.autopilot_node_id, 3);
  EXPECT_EQ(cy->setpoint.link.cyphal.subject_id, 1300);
  EXPECT_EQ(cy->setpoint.link.cyphal.mtu, 8);

  auto px = parse_process_config(base + "setpoint: {link: {kind: px4, px4: {namespace: px4_1, topic_suffix: _v1, "
                                        "offboard_rate_hz: 20}}}\n",
                                 "rt.yaml", "");
  ASSERT_TRUE(px) << px.error().message;
  EXPECT_EQ(px->setpoint.link.px4.topic_namespace, "px4_1");
  EXPECT_EQ(px->setpoint.link.px4.topic_suffix, "_v1");
  EXPECT_DOUBLE_EQ(px->setpoint.link.px4.offboard_rate_hz, 20.0);

  const auto error_of = [&](const std::string& link) {
    auto r = parse_process_config(base + "setpoint: {link: " + link + "}\n", "rt.yaml", "");
    return r ? std::string("parsed") : r.error().message;
  };
  EXPECT_NE(error_of("{kind: mavlink}").find("setpoint.link.kind"), std::string::npos) << error_of("{kind: mavlink}");
  EXPECT_NE(error_of("{kind: cyphal, cyphal: {node_id: 200}}").find("setpoint.link.cyphal.node_id"), std::string::npos);
  EXPECT_NE(error_of("{cyphal: {node_id: 5, autopilot_node_id: 5}}").find("autopilot_node_id"), std::string::npos);
  EXPECT_NE(error_of("{cyphal: {subject_id: 7509}}").find("setpoint.link.cyphal.subject_id"), std::string::npos);
  EXPECT_NE(error_of("{cyphal: {mtu: 16}}").find("setpoint.link.cyphal.mtu"), std::string::npos);
  EXPECT_NE(error_of("{cyphal: {interfce: can0}}").find("interfce"), std::string::npos);
  EXPECT_NE(error_of("{px4: {topic_suffix: v1}}").find("setpoint.link.px4.topic_suffix"), std::string::npos);
  EXPECT_NE(error_of("{px4: {namespace: a/b}}").find("setpoint.link.px4.namespace"), std::string::npos);
  EXPECT_NE(error_of("{px4: {offboard_rate_hz: 1}}").find("setpoint.link.px4.offboard_rate_hz"), std::string::npos);
}

// format_process_config_yaml writes what parse_process_config reads: a config with no default
// value in any section (and paths holding a quote, a backslash, ': ', '#' and a tab) reads
// back equal, and writing it again gives the same text; a minimal config (empty optional
// paths left out) too.
TEST(RtProcessConfig, FormatThenParseIsTheSameConfig) {
  const std::string text = R"(version: 1
scenario: '/s/a "quoted" \back: #1.yaml'
schedule: /s/schedule.yaml
log_dir: "/logs\tx"
status_period_s: 0.3
clock: {source: lockstep, timeout_s: 12.5}
launch: {sim: true, cyphal_bus: "unix:/tmp/bus.sock"}
dds: {domain_id: 17, udp_config: /s/u.xml, shm_config: /s/m.xml, shared_memory: true, roudi_config: /s/r.toml}
vio: {source: directory, rate_hz: 50, position_noise_m: 0.1, velocity_noise_mps: 0.2, seed: 9, calibration: /s/c.yaml,
      directory: /s/rec, device: /dev/video3, estimator: prior,
      window: {keyframes: 12, max_iterations: 5, keyframe_interval: 3, marginalize: true},
      relocalization: {max_s: 1.25, window_landmarks: false}, gyro: false, opencv_threads: 3}
sim: {camera_rate_hz: 15, image_noise_sigma: 3.3, disturbance_sigma_mps2: 0.5, seed: 7, texture_seed: 3,
      setpoint_input: cyphal}
planner: {method: pag, planner_config: /s/p.yaml, replan_period_s: 0.4, expected_latency_s: 0.05, goal_tolerance_m: 0.3,
          max_start_deviation_m: 0.7}
flight: {autopilot_link: autopilot_status, link_timeout_s: 0.6, estimator_timeout_s: 0.4, planner_timeout_s: 2,
         estimator_land_after_s: 3}
setpoint:
  rate_hz: 50
  max_trajectory_age_s: 1.5
  max_odometry_age_s: 0.25
  max_jump_m: 0.4
  rejoin_speed_mps: 2
  max_rejoin_distance_m: 2.5
  link:
    kind: cyphal
    status_rate_hz: 5
    cyphal: {interface: "unix:/tmp/bus.sock", node_id: 40, autopilot_node_id: 3, subject_id: 1300, mtu: 8}
    px4: {namespace: px4_1, topic_suffix: _v1, offboard_rate_hz: 20, status_timeout_s: 2}
)";
  auto a = parse_process_config(text, "a.yaml", "");
  ASSERT_TRUE(a) << a.error().message;
  const ProcessConfig defaults;
  EXPECT_NE(a->scenario, defaults.scenario);
  EXPECT_NE(a->schedule, defaults.schedule);
  EXPECT_NE(a->log_dir, defaults.log_dir);
  EXPECT_NE(a->status_period_s, defaults.status_period_s);
  EXPECT_FALSE(a->dds == defaults.dds);
  EXPECT_FALSE(a->vio == defaults.vio);
  EXPECT_FALSE(a->vio.relocalization == defaults.vio.relocalization);
  EXPECT_FALSE(a->sim == defaults.sim);
  EXPECT_FALSE(a->planner == defaults.planner);
  EXPECT_FALSE(a->flight == defaults.flight);
  EXPECT_FALSE(a->launch == defaults.launch);
  EXPECT_FALSE(a->setpoint == defaults.setpoint);
  EXPECT_FALSE(a->setpoint.link.cyphal == defaults.setpoint.link.cyphal);
  EXPECT_FALSE(a->setpoint.link.px4 == defaults.setpoint.link.px4);
  EXPECT_FALSE(a->clock == defaults.clock);
  EXPECT_EQ(a->scenario, "/s/a \"quoted\" \\back: #1.yaml");
  EXPECT_EQ(a->log_dir, "/logs\tx");

  const std::string yaml = format_process_config_yaml(*a);
  auto b = parse_process_config(yaml, "b.yaml", "");
  ASSERT_TRUE(b) << b.error().message << "\n" << yaml;
  EXPECT_EQ(b->source_path, "b.yaml");
  b->source_path = a->source_path;
  EXPECT_TRUE(*b == *a) << yaml;
  EXPECT_EQ(format_process_config_yaml(*b), yaml);

  auto minimal = parse_process_config("version: 1\nscenario: /s/s.yaml\ndds: {udp_config: /s/u.xml, shm_config: /s/m.xml}\n",
                                      "m.yaml", "/cfg");
  ASSERT_TRUE(minimal) << minimal.error().message;
  const std::string minimal_yaml = format_process_config_yaml(*minimal);
  EXPECT_EQ(minimal_yaml.find("schedule:"), std::string::npos) << minimal_yaml;
  EXPECT_EQ(minimal_yaml.find("cyphal_bus:"), std::string::npos) << minimal_yaml;
  // Written paths are resolved already: reading them from another folder changes nothing.
  auto minimal_back = parse_process_config(minimal_yaml, "m.yaml", "/elsewhere");
  ASSERT_TRUE(minimal_back) << minimal_back.error().message << "\n" << minimal_yaml;
  EXPECT_TRUE(*minimal_back == *minimal) << minimal_yaml;
}

}  // namespace
}  // namespace apace::rt

TEST(RtLauncher, ExecPrefixSplitsAtWhitespace) {
  EXPECT_TRUE(apace::rt::split_exec_prefix(nullptr).empty());
  EXPECT_TRUE(apace::rt::split_exec_prefix("  \t").empty());
  const auto p = apace::rt::split_exec_prefix(" timeout -s KILL 900\t/usr/bin/qemu-aarch64  -L /opt/sysroot ");
  ASSERT_EQ(p.size(), 7u);
  EXPECT_EQ(p.front(), "timeout");
  EXPECT_EQ(p[4], "/usr/bin/qemu-aarch64");
  EXPECT_EQ(p.back(), "/opt/sysroot");
}

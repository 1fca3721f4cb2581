// Deterministic (lock-step) replay through the real processes: tests/data/lockstep_flight.mcap
// (synthetic odometry + a goal on the paper room, `apace-log synth`) replayed by
// `apace-replay --deterministic` into apace-planner (PAG) and apace-setpoint with
// clock.source: lockstep. Two runs with fresh processes give bit-identical trajectories and
// setpoints, and (host builds) they match the digests in tests/data/lockstep_golden.txt.
//
// When the planner or the setpoint generation changes on purpose, regenerate the digests:
//   APACE_UPDATE_GOLDEN=1 ctest --test-dir build -R lockstep_replay_test
// and the log itself (only when its generator changes):
//   build/bin/apace-log synth tests/data/lockstep_flight.mcap --scenario scenarios/paper_room.yaml
#include <gtest/gtest.h>

#include <dds/dds.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include "apace/hil/log_topics.hpp"
#include "apace/hil/mcap_writer.hpp"
#include "apace/hil/renderer.hpp"
#include "apace/rt/messages.hpp"
#include "apace/scenario/scenario.hpp"
#include "rt_process_harness.hpp"
#include "rt_test_support.hpp"

namespace {
using namespace apace::rt;
using apace::rt::testing::ProcessHarness;
using apace::rt::testing::test_domain;
using apace::rt::testing::udp_config;
namespace fs = std::filesystem;

const std::string kLog = std::string(APACE_SOURCE_DIR) + "/tests/data/lockstep_flight.mcap";
const std::string kGolden = std::string(APACE_SOURCE_DIR) + "/tests/data/lockstep_golden.txt";

// The fields of a message as bytes, in declaration order (no padding: what must be identical).
class Bytes {
 public:
  template <class T>
  Bytes& add(const T& v) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    b_.insert(b_.end(), p, p + sizeof v);
    return *this;
  }
  template <class T>
  Bytes& add_n(const T* v, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) add(v[i]);
    return *this;
  }
  const std::vector<std::uint8_t>& bytes() const { return b_; }

 private:
  std::vector<std::uint8_t> b_;
};

std::vector<std::uint8_t> canonical(const msg::Trajectory& t) {
  Bytes b;
  b.add(t.header.seq).add(t.header.stamp_ns).add(t.plan_id).add(t.goal_id).add(t.start_time_ns).add(t.knot_span_s);
  b.add(t.num_position_points).add_n(t.position_m, 3u * std::min<std::uint32_t>(t.num_position_points, msg::kMaxControlPoints));
  b.add(t.num_yaw_points).add_n(t.yaw_rad, std::min<std::uint32_t>(t.num_yaw_points, msg::kMaxControlPoints));
  return b.bytes();
}
std::vector<std::uint8_t> canonical(const msg::Setpoint& s) {
  Bytes b;
  b.add(s.header.seq).add(s.header.stamp_ns).add(s.plan_id).add(s.mode).add_n(s.position_m, 3).add_n(s.velocity_mps, 3);
  b.add_n(s.acceleration_mps2, 3).add(s.yaw_rad).add(s.yaw_rate_radps);
  return b.bytes();
}

std::uint64_t fnv1a(const std::vector<std::uint8_t>& bytes, std::uint64_t h = 1469598103934665603ull) {
  for (std::uint8_t c : bytes) h = (h ^ c) * 1099511628211ull;
  return h;
}
std::string hex(std::uint64_t v) {
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

struct RunOutput {
  std::vector<std::vector<std::uint8_t>> trajectories, setpoints;
  std::string summary;  // apace-replay's JSON line
  std::string vio_log;  // apace-vio's log (with its stop line), when it ran
  double real_time_factor = 0;
};

// The digest file's text: one hash per trajectory, one over all setpoints, and the counts.
std::string digest(const RunOutput& r) {
  std::ostringstream o;
  o << "trajectories " << r.trajectories.size() << "\n";
  for (std::size_t i = 0; i < r.trajectories.size(); ++i) o << "trajectory " << i + 1 << " " << hex(fnv1a(r.trajectories[i])) << "\n";
  std::uint64_t h = 1469598103934665603ull;
  for (const auto& s : r.setpoints) h = fnv1a(s, h);
  o << "setpoints " << r.setpoints.size() << " " << hex(h) << "\n";
  return o.str();
}

// A reader that keeps every sample (reliable, transient local, keep all).
template <class T>
dds_entity_t keep_all_reader(dds_entity_t pp) {
  const dds_entity_t topic = dds_create_topic(pp, MessageTraits<T>::descriptor(), MessageTraits<T>::kTopic, nullptr, nullptr);
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
  const dds_entity_t r = dds_create_reader(pp, topic, q, nullptr);
  dds_delete_qos(q);
  return r;
}
template <class T>
void drain(dds_entity_t reader, std::vector<std::vector<std::uint8_t>>& out) {
  while (true) {
    void* buf[1] = {nullptr};
    dds_sample_info_t info[1];
    const dds_return_t n = dds_take(reader, buf, info, 1, 1);
    if (n <= 0) return;
    if (info[0].valid_data) out.push_back(canonical(*static_cast<const T*>(buf[0])));
    dds_return_loan(reader, buf, n);
  }
}
std::uint32_t matched(dds_entity_t reader) {
  dds_subscription_matched_status_t st{};
  dds_get_subscription_matched_status(reader, &st);
  return st.current_count;
}

bool wait_exit(ProcessHarness& h, pid_t pid, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (h.running(pid))
    if (std::chrono::steady_clock::now() > end) return false;
    else std::this_thread::sleep_for(std::chrono::milliseconds(20));
  return true;
}

// One deterministic run with fresh processes (apace-planner + apace-setpoint, and apace-vio
// with its simulated source first when `with_vio`); fails the test on error.
RunOutput run_once(ProcessHarness& h, const std::string& cfg, std::uint32_t domain, bool with_vio = false,
                   const std::vector<std::string>& extra_args = {}, const std::string& log = kLog) {
  RunOutput out;
  const std::string dom = std::to_string(domain);
  auto participant = Participant::create({domain, udp_config()});
  EXPECT_TRUE(participant) << participant.error().message;
  if (!participant) return out;
  const dds_entity_t pp = participant->get();
  const dds_entity_t traj_r = keep_all_reader<msg::Trajectory>(pp);
  const dds_entity_t sp_r = keep_all_reader<msg::Setpoint>(pp);
  const pid_t vio = with_vio ? h.start("apace-vio", {"--config", cfg, "--domain", dom}) : -1;
  const pid_t planner = h.start("apace-planner", {"--config", cfg, "--domain", dom});
  const pid_t setpoint = h.start("apace-setpoint", {"--config", cfg, "--domain", dom});
  // Our readers see both writers before anything is written (the processes wait for steps).
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while ((matched(traj_r) == 0 || matched(sp_r) == 0) && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_GT(matched(traj_r), 0u) << h.all_logs();
  EXPECT_GT(matched(sp_r), 0u) << h.all_logs();
  std::vector<std::string> args{log, "--config", cfg, "--domain", dom, "--deterministic", "--processes",
                                std::string(with_vio ? "apace-vio," : "") + "apace-planner,apace-setpoint",
                                "--step-timeout", "60"};
  args.insert(args.end(), extra_args.begin(), extra_args.end());
  const pid_t replay = h.start("apace-replay", args);
  EXPECT_TRUE(wait_exit(h, replay, 300)) << h.all_logs();
  const std::string replay_log = h.log_of(replay);
  EXPECT_EQ(h.stop(replay), 0) << replay_log;
  // The end command stops both processes with status 0.
  EXPECT_TRUE(wait_exit(h, planner, 20)) << h.all_logs();
  EXPECT_TRUE(wait_exit(h, setpoint, 20)) << h.all_logs();
  EXPECT_EQ(h.stop(planner), 0) << h.all_logs();
  EXPECT_EQ(h.stop(setpoint), 0) << h.all_logs();
  if (with_vio) {
    EXPECT_TRUE(wait_exit(h, vio, 20)) << h.all_logs();
    EXPECT_EQ(h.stop(vio), 0) << h.all_logs();
    out.vio_log = h.log_of(vio);
  }
  std::smatch m;
  if (std::regex_search(replay_log, m, std::regex(R"(\{"steps".*\})"))) out.summary = m[0].str();
  if (std::regex_search(out.summary, m, std::regex(R"("real_time_factor":([0-9.eE+-]+))"))) out.real_time_factor = std::stod(m[1]);
  // Every sample the processes wrote is here (reliable, keep all); give the last ones a moment.
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  drain<msg::Trajectory>(traj_r, out.trajectories);
  drain<msg::Setpoint>(sp_r, out.setpoints);
  return out;
}

std::uint64_t last_seq(const std::string& summary, const std::string& topic) {
  std::smatch m;
  if (!std::regex_search(summary, m, std::regex("\"" + topic + "\":([0-9]+)"))) return 0;
  return std::stoull(m[1]);
}

TEST(LockstepReplay, TwoRunsAreBitIdenticalAndMatchTheGolden) {
  ASSERT_TRUE(fs::exists(kLog)) << kLog;
  ProcessHarness h;
  const std::uint32_t domain = test_domain(21);
  const std::string cfg = h.write_config(domain, "clock:\n  source: lockstep\n  timeout_s: 120\n");

  const RunOutput a = run_once(h, cfg, domain);
  const RunOutput b = run_once(h, cfg, domain);
  ASSERT_FALSE(a.summary.empty()) << h.all_logs();
  ASSERT_GT(a.trajectories.size(), 2u) << a.summary;
  ASSERT_GT(a.setpoints.size(), 100u) << a.summary;
  // Nothing lost: the recorded counts are the last sequence numbers the processes reported.
  EXPECT_EQ(a.trajectories.size(), last_seq(a.summary, "trajectory")) << a.summary;
  EXPECT_EQ(a.setpoints.size(), last_seq(a.summary, "setpoint")) << a.summary;
  EXPECT_EQ(a.summary.substr(0, a.summary.find("\"wall_s\"")), b.summary.substr(0, b.summary.find("\"wall_s\"")));

  ASSERT_EQ(a.trajectories.size(), b.trajectories.size());
  for (std::size_t i = 0; i < a.trajectories.size(); ++i) EXPECT_EQ(a.trajectories[i], b.trajectories[i]) << "trajectory " << i + 1;
  ASSERT_EQ(a.setpoints.size(), b.setpoints.size());
  std::size_t differing = 0;
  for (std::size_t i = 0; i < a.setpoints.size(); ++i) differing += a.setpoints[i] != b.setpoints[i];
  EXPECT_EQ(differing, 0u) << "setpoints differing between two runs";
  std::printf("[ lockstep ] %zu trajectories, %zu setpoints, %s\n", a.trajectories.size(), a.setpoints.size(), a.summary.c_str());

  const std::string got = digest(a);
  if (std::getenv("APACE_UPDATE_GOLDEN")) {
    std::ofstream(kGolden) << "# Digests of lockstep_replay_test (tests/lockstep_replay_test.cpp says how to regenerate).\n"
                           << "# x86-64 host build; FNV-1a 64 over each message's fields.\n"
                           << got;
    GTEST_SKIP() << "wrote " << kGolden;
  }
  // The golden digests hold for the x86-64 host build; another compiler or architecture (the
  // aarch64 build contracts to FMA) may round differently: there only the run-twice check.
#if defined(__x86_64__)
  if (std::string(APACE_TEST_EMULATOR).empty()) {
    std::ifstream f(kGolden);
    ASSERT_TRUE(f) << kGolden;
    std::string want, line;
    while (std::getline(f, line))
      if (!line.empty() && line[0] != '#') want += line + "\n";
    EXPECT_EQ(got, want) << "lockstep replay differs from " << kGolden
                         << " (after an intended algorithm change: APACE_UPDATE_GOLDEN=1, see the test's header)";
  }
#endif
}

// Every lock-step wait is bounded: a process without a conductor and a conductor without its
// processes both exit 1 naming what they waited for; a process exits 0 on SIGTERM and after
// --duration.
TEST(LockstepReplay, WaitsAreBoundedAndNamed) {
  ProcessHarness h;
  const std::uint32_t domain = test_domain(22);
  const std::string dom = std::to_string(domain);
  const std::string cfg = h.write_config(domain, "clock:\n  source: lockstep\n  timeout_s: 0.5\n");
  const pid_t setpoint = h.start("apace-setpoint", {"--config", cfg, "--domain", dom});
  ASSERT_TRUE(wait_exit(h, setpoint, 20)) << h.all_logs();
  const std::string sp_log = h.log_of(setpoint);
  EXPECT_EQ(h.stop(setpoint), 1) << sp_log;
  EXPECT_NE(sp_log.find("lockstep: no first clock step"), std::string::npos) << sp_log;

  const pid_t replay = h.start("apace-replay", {kLog, "--config", cfg, "--domain", dom, "--deterministic",
                                                "--step-timeout", "0.5"});
  ASSERT_TRUE(wait_exit(h, replay, 20)) << h.all_logs();
  const std::string replay_log = h.log_of(replay);
  EXPECT_EQ(h.stop(replay), 1) << replay_log;
  EXPECT_NE(replay_log.find("0 of 2 processes (apace-planner,apace-setpoint)"), std::string::npos) << replay_log;

  const std::string slow = h.write_config(domain, "clock:\n  source: lockstep\n  timeout_s: 60\n");
  const pid_t planner = h.start("apace-planner", {"--config", slow, "--domain", dom});
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  ASSERT_TRUE(h.running(planner)) << h.all_logs();
  EXPECT_EQ(h.stop(planner, SIGTERM, 10.0), 0) << h.all_logs();  // seen within a 50 ms wait slice
  // --duration counts wall time in lock-step (the simulated clock may never come).
  const pid_t timed = h.start("apace-setpoint", {"--config", slow, "--domain", dom, "--duration", "0.5"});
  ASSERT_TRUE(wait_exit(h, timed, 20)) << h.all_logs();
  EXPECT_EQ(h.stop(timed), 0) << h.all_logs();
}

// The closed loop in lock-step: apace-vio's simulated source tracks the setpoints (step k-1's)
// and makes the odometry; only the goal is replayed, then 3 s more are stepped. Two runs are
// bit-identical (no golden file for this path: the estimator-free one above carries it).
TEST(LockstepReplay, ClosedLoopWithSimulatedVioIsBitIdentical) {
  ProcessHarness h;
  const std::uint32_t domain = test_domain(23);
  const std::string cfg = h.write_config(domain, "clock:\n  source: lockstep\n  timeout_s: 120\n");
  const std::vector<std::string> extra{"--topics", "rt/apace/goal", "--tail", "3"};
  const RunOutput a = run_once(h, cfg, domain, true, extra);
  const RunOutput b = run_once(h, cfg, domain, true, extra);
  ASSERT_FALSE(a.summary.empty()) << h.all_logs();
  ASSERT_GT(a.trajectories.size(), 2u) << a.summary;
  ASSERT_GT(a.setpoints.size(), 200u) << a.summary;
  EXPECT_GT(last_seq(a.summary, "odometry"), 200u) << a.summary;  // apace-vio's, one per step
  EXPECT_EQ(a.setpoints.size(), last_seq(a.summary, "setpoint")) << a.summary;
  EXPECT_EQ(digest(a), digest(b)) << a.summary << "\n" << b.summary;
  EXPECT_EQ(a.trajectories, b.trajectories);
  EXPECT_EQ(a.setpoints, b.setpoints);
  std::printf("[ lockstep ] closed loop: %zu trajectories, %zu setpoints, %s\n", a.trajectories.size(),
              a.setpoints.size(), a.summary.c_str());
}

// A small camera log: the paper room's stereo pairs rendered (seeded noise) along the start
// heading at 0.5 m/s, 20 Hz for 2 s, IMU batches of five 2 ms samples every 10 ms (level,
// not turning), and the scenario's fly-to goal; every byte derives from constants, so the
// file is the same each time.
void write_frames_log(const std::string& path) {
  using namespace apace;
  using namespace apace::hil;
  auto scenario = load_scenario(std::string(APACE_SOURCE_DIR) + "/scenarios/paper_room.yaml");
  ASSERT_TRUE(scenario) << scenario.error().message;
  const PinholeCamera cam = PinholeCamera::from_spec(scenario->camera);
  auto renderer = Renderer::create(*scenario, cam, RenderConfig{});
  ASSERT_TRUE(renderer) << renderer.error().message;
  auto writer = mcap::McapWriter::open(path, mcap::WriterOptions{});
  ASSERT_TRUE(writer) << writer.error().message;
  auto add = [&](const char* name) -> std::pair<const LogTopic*, std::uint16_t> {
    const LogTopic* t = find_log_topic(name);
    EXPECT_NE(t, nullptr) << name;
    if (!t) return {nullptr, 0};
    auto schema = writer->add_schema(t->schema_name(), "ros2msg", std::string(ros2_schema_text(*t)));
    auto channel = writer->add_channel(*schema, std::string(t->topic), "cdr", {});
    return {t, *channel};
  };
  const auto frames_ch = add(MessageTraits<msg::CameraFrames>::kTopic);
  const auto goal_ch = add(MessageTraits<msg::Goal>::kTopic);
  const auto imu_ch = add(MessageTraits<msg::Imu>::kTopic);
  ASSERT_TRUE(frames_ch.first && goal_ch.first && imu_ch.first);
  CdrWriter cdr;
  std::uint32_t sequence = 0;
  auto put = [&](const std::pair<const LogTopic*, std::uint16_t>& ch, const void* sample, std::uint64_t t_ns) {
    const auto bytes = cdr.serialize(*ch.first, sample);
    mcap::MessageView m;
    m.channel_id = ch.second;
    m.sequence = ++sequence;
    m.log_time_ns = m.publish_time_ns = 1'800'000'000'000'000'000ull + t_ns;
    m.data = bytes.data();
    m.size = bytes.size();
    ASSERT_TRUE(writer->write(m));
  };
  msg::Goal g{};
  stamp(g.header, msg::kFrameMapEnu, 1, 1'200'000'000ull);
  g.goal_id = 1;
  g.command = static_cast<std::uint8_t>(msg::GoalCommand::kFlyTo);
  for (int d = 0; d < 3; ++d) g.position_m[d] = scenario->goal_position_m[d];
  put(goal_ch, &g, 200'000'000ull);
  const StereoRig rig;
  const Eigen::Vector3d dir(std::cos(scenario->start_yaw_rad), std::sin(scenario->start_yaw_rad), 0.0);
  Rng noise(7);
  auto f = std::make_unique<msg::CameraFrames>();
  for (int i = 0; i < 40; ++i) {
    const double t = 0.05 * i;
    Eigen::Isometry3d T_wb = Eigen::Isometry3d::Identity();
    T_wb.linear() = Eigen::AngleAxisd(scenario->start_yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T_wb.translation() = scenario->start_position_m + 0.5 * t * dir;
    const std::uint64_t t_ns = static_cast<std::uint64_t>(i) * 50'000'000ull;
    for (std::uint64_t b = 1; i > 0 && b <= 5; ++b) {  // the 50 ms before this pair
      msg::Imu imu{};
      const std::uint64_t batch_ns = t_ns - 50'000'000ull + b * 10'000'000ull;
      imu.count = 5;
      for (std::uint32_t k = 0; k < 5; ++k) {
        imu.samples[k].stamp_ns = 1'000'000'000ull + batch_ns - (4 - k) * 2'000'000ull;
        imu.samples[k].linear_acceleration_mps2[2] = 9.81;
      }
      stamp(imu.header, msg::kFrameBodyFlu, static_cast<std::uint64_t>(5 * i + b), imu.samples[4].stamp_ns);
      put(imu_ch, &imu, batch_ns);
    }
    stamp(f->header, msg::kFrameCameraLeft, static_cast<std::uint64_t>(i + 1), 1'000'000'000ull + t_ns);
    f->width_px = msg::kImageWidthPx;
    f->height_px = msg::kImageHeightPx;
    cv::Mat left(cam.height_px, cam.width_px, CV_8UC1, f->left), right(cam.height_px, cam.width_px, CV_8UC1, f->right);
    ASSERT_TRUE(renderer->render(T_wb * rig.T_body_left(), &noise, &left, nullptr));
    ASSERT_TRUE(renderer->render(T_wb * rig.T_body_right(), &noise, &right, nullptr));
    put(frames_ch, f.get(), t_ns);
  }
  ASSERT_TRUE(writer->close());
}

// The frames path: camera pairs -> apace-vio (StereoVo on camera_topic, lock-stepped on the
// camera reader, its gyro batches gated too) -> apace-planner -> apace-setpoint, twice with
// fresh processes: the same odometry-driven trajectories and setpoints, bit for bit.
TEST(LockstepReplay, CameraFramesThroughVisualOdometryAreBitIdentical) {
  ProcessHarness h;
  const std::uint32_t domain = test_domain(24);
  const std::string log = (h.dir() / "frames.mcap").string();
  write_frames_log(log);
  if (HasFatalFailure()) return;
  const std::string src = APACE_SOURCE_DIR;
  const std::string cfg = h.write_config(domain, "clock:\n  source: lockstep\n  timeout_s: 120\n"
                                                 "vio:\n  source: camera_topic\n  rate_hz: 200\n  calibration: " +
                                                     src + "/config/camera_calibration.yaml\n");
  const std::vector<std::string> extra{"--topics", "rt/apace/camera/frames,rt/apace/goal,rt/apace/imu", "--tail", "1"};
  const RunOutput a = run_once(h, cfg, domain, true, extra, log);
  const RunOutput b = run_once(h, cfg, domain, true, extra, log);
  ASSERT_FALSE(a.summary.empty()) << h.all_logs();
  EXPECT_GE(last_seq(a.summary, "odometry"), 30u) << a.summary;  // one estimate per pair (a few may be lost)
  ASSERT_GT(a.trajectories.size(), 1u) << a.summary << "\n" << h.all_logs();
  ASSERT_GT(a.setpoints.size(), 100u) << a.summary;
  EXPECT_EQ(a.setpoints.size(), last_seq(a.summary, "setpoint")) << a.summary;
  EXPECT_EQ(digest(a), digest(b)) << a.summary << "\n" << b.summary;
  EXPECT_EQ(a.trajectories, b.trajectories);
  EXPECT_EQ(a.setpoints, b.setpoints);
  // Every IMU sample after the first processed pair reached the estimator, in both runs: 25
  // per pair after it.
  const auto gyro = [](const std::string& log, const std::string& key) {
    std::smatch m;
    return std::regex_search(log, m, std::regex("\"" + key + "\":([0-9]+)")) ? std::stoll(m[1]) : -1ll;
  };
  const auto after_first = static_cast<long long>(last_seq(a.summary, "odometry")) - 1;
  EXPECT_EQ(gyro(a.vio_log, "gyro_samples"), 25 * after_first) << a.vio_log;
  EXPECT_EQ(gyro(b.vio_log, "gyro_samples"), 25 * after_first) << b.vio_log;
  EXPECT_EQ(gyro(a.vio_log, "gyro_rejected"), 0) << a.vio_log;
  std::printf("[ lockstep ] camera frames: %zu trajectories, %zu setpoints, %s\n", a.trajectories.size(),
              a.setpoints.size(), a.summary.c_str());
}

}  // namespace

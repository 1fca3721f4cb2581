// apace-can and CyphalLink over the Unix-domain virtual bus, as separate processes: the hub
// (`apace-can bus`), a simulated autopilot (`apace-can sim-autopilot`), the link
// (`apace-can link` or a CyphalLink in this process), record / replay / decode of candump logs.
// Every process is started and stopped by PID, with timeouts.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "apace/drivers/cyphal_link.hpp"
#include "support/alloc_counter.hpp"
#include "support/run_tool.hpp"

namespace fs = std::filesystem;
namespace dr = apace::drivers;

namespace {

std::int64_t mono_us() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000 + ts.tv_nsec / 1000;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A project tool run in the background with stdout and stderr in files.
class Process {
 public:
  Process(const fs::path& dir, const std::string& name, const std::vector<std::string>& args)
      : out_(dir / (name + ".out")), err_(dir / (name + ".err")) {
    const std::string exe = std::string(APACE_BINARY_DIR) + "/bin/apace-can";
    pid_ = fork();
    if (pid_ == 0) {
      const int o = ::open(out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int e = ::open(err_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(o, 1);
      dup2(e, 2);
      const std::string launcher = APACE_TEST_EMULATOR;
      if (!launcher.empty()) {
        // Cross builds: through the emulator; `exec` keeps the PID (qemu-user delivers signals
        // to the program it runs).
        std::string cmd = "exec " + launcher + "'" + exe + "'";
        for (const auto& a : args) cmd += " '" + a + "'";
        execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
        _exit(127);
      }
      std::vector<char*> argv;
      argv.push_back(const_cast<char*>(exe.c_str()));
      for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      execv(exe.c_str(), argv.data());
      _exit(127);
    }
  }
  ~Process() { stop(SIGKILL, 1.0); }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  // Sends sig and waits up to timeout_s; returns the exit status (-1 if it had to be killed).
  int stop(int sig, double timeout_s) {
    if (pid_ <= 0) return status_;
    kill(pid_, sig);
    return wait(timeout_s);
  }
  int wait(double timeout_s) {
    if (pid_ <= 0) return status_;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    for (;;) {
      int st = 0;
      const pid_t r = waitpid(pid_, &st, WNOHANG);
      if (r == pid_) {
        pid_ = 0;
        status_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
        return status_;
      }
      if (std::chrono::steady_clock::now() > deadline) {
        kill(pid_, SIGKILL);
        waitpid(pid_, &st, 0);
        pid_ = 0;
        status_ = -1;
        return status_;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  std::string out() const { return slurp(out_); }
  std::string err() const { return slurp(err_); }
  // Waits until stdout contains `text`.
  bool wait_for(const std::string& text, double timeout_s) const {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < deadline) {
      if (out().find(text) != std::string::npos) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  }

 private:
  fs::path out_, err_;
  pid_t pid_ = 0;
  int status_ = -1;
};

class ApaceCan : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("apace_can_test_" + std::to_string(getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    bus_path_ = (dir_ / "bus.sock").string();
    iface_ = "unix:" + bus_path_;
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::unique_ptr<Process> start_bus(std::vector<std::string> extra = {}) {
    std::vector<std::string> args{"bus", iface_};
    args.insert(args.end(), extra.begin(), extra.end());
    auto p = std::make_unique<Process>(dir_, "bus", args);
    EXPECT_TRUE(p->wait_for("bus_ready", 5.0)) << p->err();
    return p;
  }
  fs::path dir_;
  std::string bus_path_, iface_;
};

std::int64_t json_int(const std::string& text, const std::string& line_key, const std::string& field) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.find(line_key) == std::string::npos) continue;
    const std::regex re("\"" + field + "\":(-?[0-9]+)");
    std::smatch m;
    if (std::regex_search(line, m, re)) return std::stoll(m[1]);
  }
  return -1;
}

const std::string kFlightLog = std::string(APACE_SOURCE_DIR) + "/tests/data/cyphal_flight.candump";

}  // namespace

TEST_F(ApaceCan, SocketCanWithoutKernelSupportFailsWithOneClearLine) {
  const int fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
  const int e = errno;
  if (fd >= 0) close(fd);
  const auto r = apace::testing::run_tool("apace-can", "dump can0 --duration 0.5");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  if (fd < 0 && e == EAFNOSUPPORT) {
    EXPECT_NE(r.err.find("socket(PF_CAN): Address family not supported by protocol"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("CONFIG_CAN"), std::string::npos) << r.err;
  } else {
    EXPECT_NE(r.err.find("can0"), std::string::npos) << r.err;  // a kernel with CAN but no can0
  }
  const auto u = apace::testing::run_tool("apace-can", "dump unix:" + (dir_ / "nobody").string() + " --duration 0.5");
  EXPECT_EQ(u.exit_code, 2);
  EXPECT_NE(u.err.find("apace-can bus"), std::string::npos) << u.err;
}

TEST_F(ApaceCan, SetpointsReachTheAutopilotInNed) {
  auto bus = start_bus();
  Process ap(dir_, "autopilot", {"sim-autopilot", iface_});
  ASSERT_TRUE(ap.wait_for("autopilot_ready", 5.0)) << ap.err();
  Process link(dir_, "link", {"link", iface_, "--duration", "3", "--rate", "100"});
  EXPECT_EQ(link.wait(10.0), 0) << link.err();
  EXPECT_EQ(ap.stop(SIGTERM, 5.0), 0) << ap.err();
  const std::string a = ap.out(), l = link.out();
  EXPECT_NE(l.find("\"state\":\"connected\""), std::string::npos) << l;
  const auto n = json_int(a, "autopilot_done", "setpoints");
  EXPECT_GE(n, 250) << a;  // 3 s at 100 Hz, minus start-up
  EXPECT_EQ(json_int(a, "autopilot_done", "malformed"), 0) << a;
  EXPECT_GE(json_int(a, "autopilot_done", "peer_heartbeats"), 2) << a;
  EXPECT_EQ(json_int(l, "link_done", "send_failures"), 0) << l;
  EXPECT_EQ(json_int(l, "link_done", "malformed"), 0) << l;
  // Clock offset from uavcan.time.Synchronization: the autopilot's clock is CLOCK_MONOTONIC
  // minus its origin, so the offset is minus the origin; later setpoints carry autopilot time.
  EXPECT_NE(l.find("\"time_offset_valid\":true"), std::string::npos) << l;
  const auto origin = json_int(a, "autopilot_ready", "clock_origin_mono_us");
  const auto offset = json_int(l, "link_done", "time_offset_us");
  EXPECT_NEAR(static_cast<double>(offset), static_cast<double>(-origin), 20'000.0) << l << a;
  const auto ts_error = json_int(a, "autopilot_done", "last_timestamp_error_us");
  EXPECT_GE(ts_error, -20'000) << a;
  EXPECT_LE(ts_error, 50'000) << a;
  // First setpoint: ENU (3, 0, 2) facing north -> NED (0, 3, -2), yaw 0.
  const std::regex re(R"("position_ned_m":\[(-?[0-9.]+),(-?[0-9.]+),(-?[0-9.]+)\],"yaw_ned_rad":(-?[0-9.]+))");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(a, m, re)) << a;
  EXPECT_NEAR(std::stod(m[1]), 0.0, 0.05);
  EXPECT_NEAR(std::stod(m[2]), 3.0, 0.05);
  EXPECT_NEAR(std::stod(m[3]), -2.0, 1e-3);
  EXPECT_NEAR(std::stod(m[4]), 0.0, 0.02);
  EXPECT_EQ(bus->stop(SIGTERM, 5.0), 0);
}

TEST_F(ApaceCan, LinkLossDetectedWithinThreeHeartbeatPeriods) {
  auto bus = start_bus();
  Process ap(dir_, "autopilot", {"sim-autopilot", iface_});
  ASSERT_TRUE(ap.wait_for("autopilot_ready", 5.0)) << ap.err();
  Process link(dir_, "link", {"link", iface_, "--duration", "20", "--until-lost"});
  ASSERT_TRUE(link.wait_for("\"state\":\"connected\"", 5.0)) << link.out() << link.err();
  std::this_thread::sleep_for(std::chrono::milliseconds(1200));
  const std::int64_t killed = mono_us();
  ap.stop(SIGKILL, 2.0);  // the autopilot dies without a word
  ASSERT_TRUE(link.wait_for("\"state\":\"lost\"", 6.0)) << link.out();
  EXPECT_EQ(link.wait(5.0), 0);
  const std::int64_t lost = json_int(link.out(), "\"state\":\"lost\"", "mono_us");
  ASSERT_GT(lost, 0);
  const double after_s = static_cast<double>(lost - killed) * 1e-6;
  RecordProperty("loss_detected_after_s", std::to_string(after_s));
  EXPECT_LE(after_s, 3.0) << "three heartbeat periods";
  EXPECT_GT(after_s, 0.5);
  EXPECT_NE(link.out().find("\"state\":\"stale\""), std::string::npos) << "stale before lost";
  bus->stop(SIGTERM, 5.0);
}

TEST_F(ApaceCan, InProcessLinkSeesBusOffAndDoesNotAllocate) {
  auto bus = start_bus();
  Process ap(dir_, "autopilot", {"sim-autopilot", iface_});
  ASSERT_TRUE(ap.wait_for("autopilot_ready", 5.0)) << ap.err();
  dr::CyphalLink link;
  dr::CyphalLinkConfig cfg;
  cfg.iface = iface_;
  ASSERT_TRUE(link.configure(cfg, mono_us()).has_value());
  dr::SetpointEnu sp;
  sp.position_enu_m = {1.0, 2.0, 3.0};
  sp.yaw_enu_rad = 0.0;
  std::size_t allocations = 0;
  const auto deadline = mono_us() + 3'000'000;
  while (mono_us() < deadline && link.health(mono_us()).state != dr::LinkState::kConnected) {
    apace::testing::AllocationCounter c;
    const auto now = mono_us();
    EXPECT_EQ(link.send_setpoint(sp, now), dr::SendResult::kOk);
    link.poll(now);
    (void)link.health(now);
    allocations += c.count();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(allocations, 0u);
  ASSERT_EQ(link.health(mono_us()).state, dr::LinkState::kConnected);
  EXPECT_EQ(link.autopilot().node_id, 1);
  EXPECT_EQ(link.last_sent().position_ned_m, (std::array<float, 3>{2.0f, 1.0f, -3.0f}));
  EXPECT_FLOAT_EQ(link.last_sent().yaw_ned_rad, static_cast<float>(M_PI / 2));
  // A controller error frame (bus-off) arrives through the bus.
  const int fd = socket(AF_UNIX, SOCK_SEQPACKET, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, bus_path_.c_str(), sizeof(addr.sun_path) - 1);
  ASSERT_EQ(connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
  canfd_frame err{};
  err.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  err.len = CAN_ERR_DLC;
  ASSERT_EQ(send(fd, &err, sizeof(err), 0), static_cast<ssize_t>(sizeof(err)));
  bool saw_off = false;
  for (int i = 0; i < 100 && !saw_off; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    link.poll(mono_us());
    saw_off = link.health(mono_us()).bus_off;
  }
  EXPECT_TRUE(saw_off);
  EXPECT_EQ(link.health(mono_us()).state, dr::LinkState::kLost);
  EXPECT_GE(link.health(mono_us()).counters.bus_errors, 1u);
  // Frames flow again (the autopilot's next heartbeat): bus-off clears.
  for (int i = 0; i < 150 && link.health(mono_us()).bus_off; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    link.poll(mono_us());
  }
  EXPECT_FALSE(link.health(mono_us()).bus_off);
  close(fd);
  const auto h = link.health(mono_us());
  EXPECT_GT(h.counters.sent_transfers, 10u);
  EXPECT_GE(h.counters.received_transfers, 1u);
  ap.stop(SIGTERM, 5.0);
  bus->stop(SIGTERM, 5.0);
}

TEST_F(ApaceCan, RecordReplayAndDecodeOverTheBus) {
  auto bus = start_bus();
  const fs::path rec = dir_ / "replayed.candump";
  Process recorder(dir_, "record", {"record", iface_, rec.string(), "--duration", "5"});
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // recorder connected
  const auto r = apace::testing::run_tool("apace-can", "replay " + kFlightLog + " " + iface_);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  recorder.stop(SIGTERM, 5.0);
  const auto a = apace::testing::run_tool("apace-can", "decode " + kFlightLog);
  const auto b = apace::testing::run_tool("apace-can", "decode " + rec.string());
  EXPECT_EQ(a.exit_code, 0) << a.err;
  EXPECT_EQ(b.exit_code, 0) << b.err;
  EXPECT_GT(json_int(a.out, "\"lines\"", "setpoints"), 50);
  EXPECT_EQ(json_int(a.out, "\"lines\"", "setpoints"), json_int(b.out, "\"lines\"", "setpoints"));
  EXPECT_EQ(json_int(a.out, "\"lines\"", "heartbeats"), json_int(b.out, "\"lines\"", "heartbeats"));
  bus->stop(SIGTERM, 5.0);
}

TEST_F(ApaceCan, DecodeReportsTruncatedAndCorruptLogsWithLineNumbers) {
  const auto good = apace::testing::run_tool("apace-can", "decode " + kFlightLog);
  ASSERT_EQ(good.exit_code, 0) << good.err;
  EXPECT_NE(good.out.find("uavcan.node.Heartbeat.1.0 uptime_s="), std::string::npos);
  EXPECT_NE(good.out.find("apace.SetpointNed seq="), std::string::npos);
  std::vector<std::string> lines;
  {
    std::ifstream in(kFlightLog);
    std::string l;
    while (std::getline(in, l)) lines.push_back(l);
  }
  ASSERT_GT(lines.size(), 20u);
  // Truncated in the middle of line 11 (the file ends there).
  {
    std::ofstream out(dir_ / "truncated.candump");
    for (int i = 0; i < 10; ++i) out << lines[static_cast<std::size_t>(i)] << "\n";
    out << lines[10].substr(0, lines[10].size() / 2 + 1);
  }
  const auto t = apace::testing::run_tool("apace-can", "decode " + (dir_ / "truncated.candump").string());
  EXPECT_EQ(t.exit_code, 1);
  EXPECT_NE(t.err.find("truncated.candump:11: malformed line"), std::string::npos) << t.err;
  // A garbage line 7, and a flipped data byte in the twelfth setpoint frame (the setpoints of the
  // flight log go over Classic CAN: nine frames with the transfer CRC in the last one).
  std::size_t flipped = 0;
  {
    std::ofstream out(dir_ / "corrupt.candump");
    int setpoint_frames = 0;
    for (std::size_t i = 0; i < lines.size(); ++i) {
      std::string l = lines[i];
      if (i == 6) l = "(12.5) can0 nonsense";
      const auto at = l.find(" 0864B02A#");
      if (at != std::string::npos && ++setpoint_frames == 12) {
        char& c = l[at + 10];
        c = c == '0' ? '1' : '0';
        flipped = i + 1;
      }
      out << l << "\n";
    }
  }
  ASSERT_GT(flipped, 7u);
  const auto c = apace::testing::run_tool("apace-can", "decode " + (dir_ / "corrupt.candump").string());
  EXPECT_EQ(c.exit_code, 1);
  EXPECT_NE(c.err.find("corrupt.candump:7: malformed line"), std::string::npos) << c.err;
  EXPECT_NE(c.err.find("frame rejected: crc_error"), std::string::npos) << c.err;
  // A log that starts inside a transfer (the first four frames cut off) is not malformed.
  {
    std::ofstream out(dir_ / "midway.candump");
    std::size_t first = 0;
    while (first < lines.size() && lines[first].find(" 0864B02A#") == std::string::npos) ++first;
    for (std::size_t i = first + 4; i < lines.size(); ++i) out << lines[i] << "\n";
  }
  const auto m = apace::testing::run_tool("apace-can", "decode " + (dir_ / "midway.candump").string());
  EXPECT_EQ(m.exit_code, 0) << m.err;
  EXPECT_NE(m.err.find("note: frame out of sequence"), std::string::npos) << m.err;
  EXPECT_EQ(json_int(m.out, "\"lines\"", "out_of_sequence_frames"), 5) << m.out;
  const auto missing = apace::testing::run_tool("apace-can", "decode " + (dir_ / "none.candump").string());
  EXPECT_EQ(missing.exit_code, 2);
  const auto bad = apace::testing::run_tool("apace-can", "frobnicate");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("unknown command"), std::string::npos);
}

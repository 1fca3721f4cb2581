// apace-latency: camera-frame hand-off latency (640x480 mono stereo pair, 614 KB) between two
// processes over iceoryx shared memory and over loopback UDP, and the wake-up lateness of a
// 100 Hz periodic loop (the setpoint loop's timing).
//   apace-latency [--samples N] [--rate HZ] [--transport shm|udp|both] [--loop-seconds S] [--fifo PRIO]
//                 [--wait waitset|loop|listener|poll]
// How the subscriber learns of a sample (--wait): waitset (a thread blocked in
// dds_waitset_wait, the default), loop (the processes' own path: a ClockedLoop woken by the
// reader, as apace-vio takes camera frames), listener (Cyclone's data-available callback, on the thread
// that delivers the sample: for SHM the iceoryx listener thread, for UDP the receive thread),
// poll (busy dds_take: a lower bound that burns a core; --poll is the same).
// The coordinator itself never joins DDS: it starts RouDi (for shm, when none runs), then a
// subscriber and a publisher (this executable with --role), and stops them by PID, RouDi
// last. Latency = subscriber's CLOCK_MONOTONIC at take minus the stamp the publisher wrote
// just before dds_write (one machine, one clock). Prints one JSON object.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>
#include <vector>

#include "apace/rt/clocked_loop.hpp"
#include "apace/rt/messages.hpp"
#include "apace/rt/periodic_loop.hpp"
#include "apace/rt/schedule.hpp"
#include "apace/rt/shm_probe.hpp"

extern char** environ;

namespace {
using namespace apace;
using namespace apace::rt;

std::string source_path(const char* rel) { return std::string(APACE_SOURCE_DIR) + "/" + rel; }
std::string config_for(const std::string& transport) {
  return source_path(transport == "shm" ? "config/cyclonedds-shm.xml" : "config/cyclonedds.xml");
}

std::atomic<bool> g_stop{false};
extern "C" void on_term(int) { g_stop.store(true); }

int run_pub(const std::string& transport, std::uint32_t domain, double rate_hz) {
  signal(SIGTERM, on_term);
  auto p = Participant::create({domain, config_for(transport)});
  if (!p) {
    std::cerr << p.error().message << "\n";
    return 1;
  }
  auto topic = Topic<msg::CameraFrames>::create(*p);
  auto writer = Writer<msg::CameraFrames>::create(*p, *topic);
  if (!topic || !writer) return 1;
  if ((transport == "shm") != writer->loan_available()) {
    std::cerr << "apace-latency pub: loan available = " << writer->loan_available() << " on " << transport << "\n";
    return 1;
  }
  while (writer->matched_readers() == 0 && !g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let the iceoryx connection settle
  PeriodicLoop loop(static_cast<std::int64_t>(1e9 / rate_hz));
  std::uint64_t seq = 0;
  std::atomic<bool> done{false};
  auto r = loop.run([&](std::uint64_t) noexcept {
    if (g_stop.load()) {
      done = true;
      return;
    }
    (void)writer->publish([&](msg::CameraFrames& f) noexcept {
      f.width_px = msg::kImageWidthPx;
      f.height_px = msg::kImageHeightPx;
      f.left[0] = static_cast<std::uint8_t>(seq);
      f.right[0] = static_cast<std::uint8_t>(seq);
      stamp(f.header, msg::kFrameCameraLeft, ++seq, monotonic_ns());
    });
  }, done);
  std::cerr << "apace-latency pub " << transport << ": loaned " << writer->counters().loaned << " copied "
            << writer->counters().copied << "\n";
  return r ? 0 : 1;
}

// The subscriber's record of hand-offs; filled by one thread at a time (the waiting thread,
// or the listener callback while the main thread only reads `count`).
struct Arrivals {
  std::vector<std::int64_t> latency_ns;
  std::uint64_t last_seq = 0, skipped = 0;
  std::atomic<std::size_t> count{0};
  std::size_t wanted = 0;
  void take_all(Reader<msg::CameraFrames>& reader) noexcept {
    for (;;) {
      auto r = reader.take_visit([&](const msg::CameraFrames& f) {
        const std::uint64_t now = monotonic_ns();
        if (last_seq != 0 && f.header.seq > last_seq + 1) skipped += f.header.seq - last_seq - 1;
        last_seq = f.header.seq;
        if (latency_ns.size() < wanted) latency_ns.push_back(static_cast<std::int64_t>(now - f.header.stamp_ns));
      });
      if (!r || *r == 0) break;
    }
    count.store(latency_ns.size(), std::memory_order_release);
  }
};

extern "C" void on_frames_available(dds_entity_t, void* arg) {
  auto* ctx = static_cast<std::pair<Arrivals*, Reader<msg::CameraFrames>*>*>(arg);
  ctx->first->take_all(*ctx->second);
}

int run_sub(const std::string& transport, std::uint32_t domain, std::size_t samples, const std::string& out,
            const std::string& wait) {
  auto p = Participant::create({domain, config_for(transport)});
  if (!p) {
    std::cerr << p.error().message << "\n";
    return 1;
  }
  auto topic = Topic<msg::CameraFrames>::create(*p);
  auto reader = Reader<msg::CameraFrames>::create(*p, *topic);
  auto ws = WaitSet::create(*p);
  if (!topic || !reader || !ws || !ws->attach_reader(reader->get())) return 1;
  Arrivals a;
  a.wanted = samples;
  a.latency_ns.reserve(samples);
  std::pair<Arrivals*, Reader<msg::CameraFrames>*> ctx{&a, &*reader};
  dds_listener_t* listener = nullptr;
  if (wait == "listener") {
    listener = dds_create_listener(&ctx);
    dds_lset_data_available(listener, on_frames_available);
    if (dds_set_listener(reader->get(), listener) != DDS_RETCODE_OK) return 1;
  }
  const std::uint64_t deadline = monotonic_ns() + 300'000'000'000ull;
  if (wait == "loop") {
    std::atomic<bool> interrupt{false}, done{false};
    auto loop = ClockedLoop::create(*p, "apace-latency", 1'000'000'000, ClockSettings{}, interrupt);
    if (!loop || !loop->wake_on(*reader)) return 1;
    (void)loop->run([&](std::uint64_t now) noexcept {
      a.take_all(*reader);
      if (a.latency_ns.size() >= samples || now >= deadline) done = true;
    }, done);
  }
  while (a.count.load(std::memory_order_acquire) < samples && monotonic_ns() < deadline) {
    if (wait == "listener") {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      continue;
    }
    if (wait == "waitset") {
      auto w = ws->wait(1'000'000'000);
      if (!w) return 1;
    }
    a.take_all(*reader);
  }
  if (listener != nullptr) {
    dds_set_listener(reader->get(), nullptr);  // no callback runs after this returns
    dds_delete_listener(listener);
  }
  auto& lat = a.latency_ns;
  std::sort(lat.begin(), lat.end());
  auto q = [&](double f) {
    return lat.empty() ? 0.0 : static_cast<double>(lat[static_cast<std::size_t>(f * static_cast<double>(lat.size() - 1))]);
  };
  std::ofstream o(out);
  o << "{\"transport\":\"" << transport << "\",\"samples\":" << lat.size() << ",\"skipped_seq\":" << a.skipped
    << ",\"p50_us\":" << q(0.5) / 1000.0 << ",\"p99_us\":" << q(0.99) / 1000.0
    << ",\"max_us\":" << (lat.empty() ? 0.0 : static_cast<double>(lat.back())) / 1000.0 << ",\"wait\":\"" << wait
    << "\"}";
  return lat.size() == samples ? 0 : 1;
}

pid_t spawn_self(const std::string& self, const std::vector<std::string>& args) {
  std::vector<std::string> argv_s{self};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  return posix_spawn(&pid, argv_s[0].c_str(), nullptr, nullptr, argv.data(), environ) == 0 ? pid : -1;
}

int wait_pid(pid_t pid, double timeout_s) {
  int status = 0;
  const std::uint64_t end = monotonic_ns() + static_cast<std::uint64_t>(timeout_s * 1e9);
  while (monotonic_ns() < end) {
    if (waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return -1;
}

std::string read_file(const std::string& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::string measure_handoff(const std::string& self, const std::string& transport, std::size_t samples, double rate,
                            const std::string& wait) {
  const std::uint32_t domain = 200u + static_cast<std::uint32_t>(getpid() % 25);
  const std::string out = (std::filesystem::temp_directory_path() / ("apace_latency_" + transport + "_" +
                                                                      std::to_string(getpid()) + ".json")).string();
  std::vector<std::string> sub_args{"--role", "sub", "--transport", transport, "--domain", std::to_string(domain),
                                    "--samples", std::to_string(samples), "--out", out, "--wait", wait};
  const pid_t sub = spawn_self(self, sub_args);
  const pid_t pub = spawn_self(self, {"--role", "pub", "--transport", transport, "--domain", std::to_string(domain),
                                      "--rate", std::to_string(rate)});
  const double timeout = static_cast<double>(samples) / rate * 3 + 30;
  const int sub_rc = wait_pid(sub, timeout);
  kill(pub, SIGTERM);
  wait_pid(pub, 10);
  std::string json = read_file(out);
  std::filesystem::remove(out);
  if (sub_rc != 0 || json.empty()) return "{\"transport\":\"" + transport + "\",\"error\":\"subscriber failed\"}";
  return json;
}

std::string measure_loop(double seconds, int fifo_priority) {
  if (fifo_priority > 0) {
    Schedule s;
    s.lock_memory = true;
    ThreadSchedule t{"apace-latency", "loop", 0.01, fifo_priority, -1};
    for (const auto& r : apply_schedule(s, t).refused) std::cerr << "apace-latency: refused: " << r << "\n";
  }
  PeriodicLoop loop(10'000'000);
  std::atomic<bool> stop{false};
  (void)loop.run([](std::uint64_t) noexcept {}, stop, static_cast<std::uint64_t>(seconds * 100));
  const auto& l = loop.stats().lateness;
  std::ostringstream o;
  o << "{\"rate_hz\":100,\"iterations\":" << l.count() << ",\"sched_fifo_priority\":" << fifo_priority
    << ",\"lateness_mean_us\":" << l.mean_ns() / 1000.0
    << ",\"lateness_p50_upper_us\":" << static_cast<double>(l.quantile_upper_ns(0.5)) / 1000.0
    << ",\"lateness_p99_upper_us\":" << static_cast<double>(l.quantile_upper_ns(0.99)) / 1000.0
    << ",\"lateness_max_us\":" << static_cast<double>(l.max_ns()) / 1000.0
    << ",\"histogram\":" << l.to_json() << "}";
  return o.str();
}

}  // namespace

int main(int argc, char** argv) {
  std::string role, transport = "both", out;
  std::size_t samples = 10000;
  double rate = 500.0, loop_seconds = 10.0;
  int fifo = 0;
  std::string wait = "waitset";
  std::uint32_t domain = 200;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "apace-latency: " << a << " needs a value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::cout << "usage: apace-latency [--samples N] [--rate HZ] [--transport shm|udp|both] [--loop-seconds S] [--fifo PRIO]\n"
                   "                     [--wait waitset|loop|listener|poll]\n"
                   "Camera-frame (640x480 stereo) hand-off latency between two processes, shared memory vs UDP,\n"
                   "and 100 Hz loop wake-up lateness. Prints JSON.\n";
      return 0;
    }
    if (a == "--role") role = next();
    else if (a == "--transport") transport = next();
    else if (a == "--samples") samples = std::stoul(next());
    else if (a == "--rate") rate = std::stod(next());
    else if (a == "--loop-seconds") loop_seconds = std::stod(next());
    else if (a == "--fifo") fifo = std::stoi(next());
    else if (a == "--domain") domain = static_cast<std::uint32_t>(std::stoul(next()));
    else if (a == "--out") out = next();
    else if (a == "--poll") wait = "poll";
    else if (a == "--wait") wait = next();
    else {
      std::cerr << "apace-latency: unknown option '" << a << "'\n";
      return 2;
    }
  }
  if (wait != "waitset" && wait != "loop" && wait != "listener" && wait != "poll") {
    std::cerr << "apace-latency: --wait must be waitset, loop, listener or poll (not '" << wait << "')\n";
    return 2;
  }
  if (role == "pub") return run_pub(transport, domain, rate);
  if (role == "sub") return run_sub(transport, domain, samples, out, wait);

  std::error_code ec;
  const std::string self = std::filesystem::read_symlink("/proc/self/exe", ec).string();
  std::ostringstream result;
  result << "{\"loop\":" << measure_loop(loop_seconds, fifo);
  if (transport == "udp" || transport == "both") result << ",\"udp\":" << measure_handoff(self, "udp", samples, rate, wait);
  if (transport == "shm" || transport == "both") {
    pid_t roudi = -1;
    if (!probe_roudi().running) {
      roudi = spawn_self("/usr/bin/iox-roudi", {"-c", source_path("config/roudi.toml"), "-l", "warning"});
      const std::uint64_t end = monotonic_ns() + 5'000'000'000ull;
      while (!probe_roudi().running && monotonic_ns() < end) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    result << ",\"shm\":" << measure_handoff(self, "shm", samples, rate, wait);
    if (roudi > 0) {
      kill(roudi, SIGTERM);
      wait_pid(roudi, 10);
    }
  }
  result << "}";
  std::cout << result.str() << "\n";
  return 0;
}

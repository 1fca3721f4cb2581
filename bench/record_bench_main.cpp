// apace-record-bench: CPU of apace-record while it records a 640x480 stereo stream at 30 Hz
// (CameraFrames_, 614 KB) plus 100 Hz odometry, over loopback UDP. Starts build/bin/apace-record
// as a child process, publishes from this process, stops the recorder with SIGINT and reads
// the child's user + system CPU time from wait4(): the figure docs/PERFORMANCE.md reports.
//   apace-record-bench [--duration S] [--compression zstd|lz4|none] [--domain N]
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "apace/hil/mcap_reader.hpp"
#include "apace/rt/messages.hpp"

extern char** environ;

int main(int argc, char** argv) {
  using namespace apace::rt;
  double duration_s = 10.0;
  std::string compression = "zstd";
  int domain = 77;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if ((a == "--duration" || a == "--compression" || a == "--domain") && i + 1 < argc) {
      const std::string v = argv[++i];
      if (a == "--duration") duration_s = std::atof(v.c_str());
      if (a == "--compression") compression = v;
      if (a == "--domain") domain = std::atoi(v.c_str());
    } else if (a == "--help" || a == "-h") {
      std::printf("usage: apace-record-bench [--duration S] [--compression zstd|lz4|none] [--domain N]\n");
      return 0;
    } else {
      std::fprintf(stderr, "apace-record-bench: unknown argument '%s'\n", a.c_str());
      return 2;
    }
  }
  if (!(duration_s > 0) || duration_s > 3600) {
    std::fprintf(stderr, "apace-record-bench: --duration: seconds in (0, 3600]\n");
    return 2;
  }
  const auto exe_dir = std::filesystem::canonical("/proc/self/exe").parent_path();
  const std::string recorder = (exe_dir / "apace-record").string();
  const std::string config = std::string(APACE_SOURCE_DIR) + "/config/rt.yaml";
  const std::string out = (std::filesystem::temp_directory_path() / ("apace_record_bench_" + std::to_string(getpid()) + ".mcap")).string();

  auto participant = Participant::create({static_cast<std::uint32_t>(domain), std::string(APACE_SOURCE_DIR) + "/config/cyclonedds.xml"});
  if (!participant) {
    std::fprintf(stderr, "apace-record-bench: %s\n", participant.error().message.c_str());
    return 1;
  }
  auto cam_topic = Topic<msg::CameraFrames>::create(*participant);
  auto odo_topic = Topic<msg::Odometry>::create(*participant);
  auto cam = Writer<msg::CameraFrames>::create(*participant, *cam_topic);
  auto odo = Writer<msg::Odometry>::create(*participant, *odo_topic);
  if (!cam || !odo) {
    std::fprintf(stderr, "apace-record-bench: cannot create writers\n");
    return 1;
  }
  std::vector<std::string> args = {recorder, "--config", config, "--domain", std::to_string(domain), "--out", out,
                                   "--topics", "rt/apace/camera/frames,rt/apace/vio/odometry", "--compression", compression};
  std::vector<char*> cargs;
  for (auto& s : args) cargs.push_back(s.data());
  cargs.push_back(nullptr);
  pid_t pid = -1;
  if (posix_spawn(&pid, recorder.c_str(), nullptr, nullptr, cargs.data(), environ) != 0) {
    std::fprintf(stderr, "apace-record-bench: cannot start %s\n", recorder.c_str());
    return 1;
  }
  const auto match_end = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while ((cam->matched_readers() == 0 || odo->matched_readers() == 0) && std::chrono::steady_clock::now() < match_end)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  if (cam->matched_readers() == 0) {
    ::kill(pid, SIGKILL);
    waitpid(pid, nullptr, 0);
    std::fprintf(stderr, "apace-record-bench: the recorder never matched\n");
    return 1;
  }
  // Camera-like content: a random texture that moves 3 px per frame plus fresh sensor noise
  // (0..7 grey levels) in every image, so neither a chunk nor a frame repeats itself.
  constexpr std::size_t kW = msg::kImageWidthPx, kH = msg::kImageHeightPx, kTexW = 2 * kW;
  std::vector<std::uint8_t> texture(kTexW * kH);
  std::mt19937 rng(1);
  for (std::size_t i = 0; i < texture.size(); ++i) texture[i] = static_cast<std::uint8_t>(40 + (rng() % 64) * 2 + ((i / 8) % 2) * 40);
  std::uint64_t noise = 88172645463325252ull;
  const auto render = [&](std::uint8_t* img, std::uint64_t frame, std::size_t shift) {
    for (std::size_t y = 0; y < kH; ++y)
      for (std::size_t x = 0; x < kW; ++x) {
        noise ^= noise << 13, noise ^= noise >> 7, noise ^= noise << 17;  // xorshift64
        img[y * kW + x] = static_cast<std::uint8_t>(texture[y * kTexW + (x + frame * 3 + shift) % kTexW] + (noise & 7));
      }
  };
  const auto start = std::chrono::steady_clock::now();
  std::uint64_t frames = 0, odoms = 0;
  auto next_frame = start, next_odo = start;
  while (std::chrono::steady_clock::now() - start < std::chrono::duration<double>(duration_s)) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= next_frame) {
      ++frames;
      (void)cam->publish([&](msg::CameraFrames& f) {
        stamp(f.header, msg::kFrameCameraLeft, frames, 0);
        f.width_px = msg::kImageWidthPx;
        f.height_px = msg::kImageHeightPx;
        render(f.left, frames, 0);
        render(f.right, frames, 17);  // the right camera sees the texture shifted by the disparity
      });
      next_frame += std::chrono::microseconds(33333);
    }
    if (now >= next_odo) {
      ++odoms;
      (void)odo->publish([&](msg::Odometry& o) {
        o = msg::Odometry{};
        stamp(o.header, msg::kFrameMapEnu, odoms, 0);
        o.orientation_xyzw[3] = 1.0;
      });
      next_odo += std::chrono::milliseconds(10);
    }
    std::this_thread::sleep_until(std::min(next_frame, next_odo));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ::kill(pid, SIGINT);
  int status = 0;
  rusage ru{};
  wait4(pid, &status, 0, &ru);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double cpu = static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
                     1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  const auto bytes = std::filesystem::exists(out) ? std::filesystem::file_size(out) : 0;
  std::printf("apace-record-bench: compression=%s duration_s=%.1f frames=%llu odometry=%llu recorder_exit=%d\n",
              compression.c_str(), duration_s, static_cast<unsigned long long>(frames),
              static_cast<unsigned long long>(odoms), WIFEXITED(status) ? WEXITSTATUS(status) : -1);
  std::printf("recorder cpu: user %.2f s + sys %.2f s over %.2f s wall = %.1f %% of one core; file %.1f MB (%.1f MB/s of input %.1f MB/s)\n",
              static_cast<double>(ru.ru_utime.tv_sec) + 1e-6 * static_cast<double>(ru.ru_utime.tv_usec),
              static_cast<double>(ru.ru_stime.tv_sec) + 1e-6 * static_cast<double>(ru.ru_stime.tv_usec), wall,
              100.0 * cpu / wall, static_cast<double>(bytes) / 1e6, static_cast<double>(bytes) / 1e6 / wall,
              static_cast<double>(frames) * 614444.0 / 1e6 / wall);
  // What reached the file, from its summary (frames on the reliable topic should all be there).
  std::uint64_t recorded_frames = 0, recorded_odometry = 0;
  if (auto r = apace::hil::mcap::McapReader::open_file(out)) {
    if (auto s = r->read_summary(); s && s->statistics) {
      for (const auto& [id, n] : s->statistics->channel_message_counts)
        for (const auto& c : s->channels)
          if (c.id == id) (c.topic == "rt/apace/camera/frames" ? recorded_frames : recorded_odometry) += n;
    } else {
      std::printf("recorded file has no valid summary\n");
    }
  }
  std::printf("recorded: %llu of %llu frames, %llu of %llu odometry\n", static_cast<unsigned long long>(recorded_frames),
              static_cast<unsigned long long>(frames), static_cast<unsigned long long>(recorded_odometry),
              static_cast<unsigned long long>(odoms));
  std::filesystem::remove(out);
  return WIFEXITED(status) && WEXITSTATUS(status) == 0 ? 0 : 1;
}

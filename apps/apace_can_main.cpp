// apace-can: Cyphal/CAN tools over SocketCAN or the Unix-domain virtual bus (unix:PATH).
//   apace-can bus unix:PATH [--drop P] [--delay-ms D] [--seed S] [--duration S]
//   apace-can dump IFACE [--duration S] [--count N] [--setpoint-subject N]
//   apace-can record IFACE FILE [--duration S] [--count N] [--log-iface NAME]
//   apace-can replay FILE IFACE [--fast]
//   apace-can decode FILE [--setpoint-subject N]
//   apace-can sim-autopilot IFACE [--node-id N] [--setpoint-subject N] [--duration S]
//   apace-can link IFACE [--rate HZ] [--duration S] [--until-lost] [--node-id N]
//                        [--autopilot-node-id N] [--setpoint-subject N] [--mtu 8|64]
// Exit status: 0 success, 1 a failure at run time (or malformed input for decode/replay),
// 2 bad usage or an interface that cannot be opened; one line on stderr.
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "apace/app/cli.hpp"
#include "apace/core/rng.hpp"
#include "apace/cyphal/candump.hpp"
#include "apace/cyphal/messages.hpp"
#include "apace/cyphal/reassembler.hpp"
#include "apace/cyphal/transfer.hpp"
#include "apace/drivers/can_socket.hpp"
#include "apace/drivers/cyphal_link.hpp"

namespace {

using apace::cyphal::CanFrame;
namespace cy = apace::cyphal;
namespace dr = apace::drivers;

constexpr const char* kUsage =
    "usage: apace-can COMMAND ...\n"
    "  bus unix:PATH [--drop P] [--delay-ms D] [--seed S] [--duration S]\n"
    "      virtual CAN bus hub: forwards every frame to every other connected peer;\n"
    "      --drop drops each forwarded frame with probability P, --delay-ms holds it D ms\n"
    "  dump IFACE [--duration S] [--count N] [--setpoint-subject N]\n"
    "      prints frames (candump -l format) and the transfers decoded from them\n"
    "  record IFACE FILE [--duration S] [--count N] [--log-iface NAME]\n"
    "      writes received frames to FILE in candump -l format (interface name NAME, default can0)\n"
    "  replay FILE IFACE [--fast]\n"
    "      sends the frames of a candump log with their original spacing (--fast: at once)\n"
    "  decode FILE [--setpoint-subject N]\n"
    "      decoded transfers of a candump log; malformed lines and rejected frames (bad ID or\n"
    "      tail, CRC) reported with line numbers, exit 1 if there are any; frames out of\n"
    "      sequence (log starts inside a transfer, lost frames) are noted\n"
    "  sim-autopilot IFACE [--node-id N] [--setpoint-subject N] [--duration S]\n"
    "      simulated autopilot: Heartbeat at 1 Hz, decodes setpoints, prints a JSON summary\n"
    "  link IFACE [--rate HZ] [--duration S] [--until-lost] [--node-id N] [--autopilot-node-id N]\n"
    "       [--setpoint-subject N] [--mtu 8|64]\n"
    "      the CyphalLink sending a circle of setpoints; JSON line per link-state change\n"
    "IFACE is a SocketCAN interface (can0) or unix:PATH (the virtual bus of `apace-can bus`).\n";

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }
void install_signals() {
  struct sigaction sa{};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);
}

std::int64_t mono_us() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000 + ts.tv_nsec / 1000;
}

int usage_error(const std::string& what) {
  std::cerr << "apace-can: " << what << "\n";
  return 2;
}

bool parse_number(const std::string& text, double lo, double hi, double* out) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || errno != 0 || !(v >= lo && v <= hi)) return false;
  *out = v;
  return true;
}

struct Options {
  const apace::CliArgs* args;
  std::string error;
  double get(const std::string& key, double fallback, double lo, double hi) {
    auto v = args->get(key);
    if (!v) return fallback;
    double out = fallback;
    if (!parse_number(*v, lo, hi, &out) && error.empty()) {
      error = key + " '" + *v + "' is not a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    }
    return out;
  }
};

std::string hex_bytes(const std::uint8_t* p, std::size_t n) {
  static const char* k = "0123456789abcdef";
  std::string s;
  for (std::size_t i = 0; i < n; ++i) {
    s += k[p[i] >> 4];
    s += k[p[i] & 15];
  }
  return s;
}

std::string describe(const cy::Transfer& t, std::uint16_t setpoint_subject) {
  char head[128];
  std::snprintf(head, sizeof(head), "transfer t=%lld.%06lld src=%u subject=%u prio=%u tid=%u frames=%u ",
                static_cast<long long>(t.timestamp_us / 1'000'000), static_cast<long long>(t.timestamp_us % 1'000'000),
                static_cast<unsigned>(t.id.source_node_id), static_cast<unsigned>(t.id.subject_id),
                static_cast<unsigned>(t.id.priority), static_cast<unsigned>(t.transfer_id),
                static_cast<unsigned>(t.frame_count));
  std::string s = head;
  char body[320];
  if (t.id.subject_id == cy::kHeartbeatSubjectId) {
    cy::Heartbeat hb;
    if (cy::deserialize(t.payload, t.size, &hb)) {
      std::snprintf(body, sizeof(body), "uavcan.node.Heartbeat.1.0 uptime_s=%u health=%s mode=%s vendor_status=%u",
                    hb.uptime_s, cy::health_name(hb.health), cy::mode_name(hb.mode),
                    static_cast<unsigned>(hb.vendor_specific_status_code));
      return s + body;
    }
    return s + "uavcan.node.Heartbeat.1.0 MALFORMED (" + std::to_string(t.size) + " bytes)";
  }
  if (t.id.subject_id == cy::kTimeSyncSubjectId) {
    cy::TimeSync ts;
    if (cy::deserialize(t.payload, t.size, &ts)) {
      std::snprintf(body, sizeof(body), "uavcan.time.Synchronization.1.0 previous_transmission_timestamp_us=%llu",
                    static_cast<unsigned long long>(ts.previous_transmission_timestamp_us));
      return s + body;
    }
    return s + "uavcan.time.Synchronization.1.0 MALFORMED (" + std::to_string(t.size) + " bytes)";
  }
  if (t.id.subject_id == setpoint_subject) {
    cy::SetpointNed sp;
    if (cy::deserialize(t.payload, t.size, &sp)) {
      std::snprintf(body, sizeof(body),
                    "apace.SetpointNed seq=%u timestamp_us=%llu position_ned_m=[%.3f,%.3f,%.3f] "
                    "velocity_ned_mps=[%.3f,%.3f,%.3f] acceleration_ned_mps2=[%.3f,%.3f,%.3f] yaw_ned_rad=%.4f "
                    "yaw_rate_ned_radps=%.4f",
                    sp.sequence, static_cast<unsigned long long>(sp.timestamp_us), sp.position_ned_m[0],
                    sp.position_ned_m[1], sp.position_ned_m[2], sp.velocity_ned_mps[0], sp.velocity_ned_mps[1],
                    sp.velocity_ned_mps[2], sp.acceleration_ned_mps2[0], sp.acceleration_ned_mps2[1],
                    sp.acceleration_ned_mps2[2], sp.yaw_ned_rad, sp.yaw_rate_ned_radps);
      return s + body;
    }
    return s + "apace.SetpointNed MALFORMED (" + std::to_string(t.size) + " bytes)";
  }
  return s + "payload=" + hex_bytes(t.payload, t.size);
}

cy::ReassemblerConfig decoder_config(std::uint16_t setpoint_subject) {
  cy::ReassemblerConfig rc;
  rc.subscriptions = {{cy::kHeartbeatSubjectId, 12}, {cy::kTimeSyncSubjectId, 7}, {setpoint_subject, 64}};
  rc.max_sessions = 64;
  return rc;
}

std::string frame_line(const CanFrame& f, const std::string& iface) {
  char buf[256];
  const std::size_t n = cy::format_candump_line(f, iface, buf, sizeof(buf));
  return std::string(buf, n);
}

// ---------------------------------------------------------------------------- bus
struct Pending {
  std::int64_t release_us;
  int from;
  std::uint8_t rec[dr::kRecordSize];
};

int cmd_bus(const std::vector<std::string>& pos, Options& o) {
  if (pos.size() != 2 || pos[1].rfind("unix:", 0) != 0) return usage_error("usage: apace-can bus unix:PATH");
  const double drop = o.get("--drop", 0.0, 0.0, 1.0);
  const double delay_ms = o.get("--delay-ms", 0.0, 0.0, 10'000.0);
  const double seed = o.get("--seed", 1.0, 0.0, 1e15);
  const double duration = o.get("--duration", 0.0, 0.0, 1e7);
  if (!o.error.empty()) return usage_error(o.error);
  const std::string path = pos[1].substr(5);
  sockaddr_un addr{};
  if (path.empty() || path.size() >= sizeof(addr.sun_path)) return usage_error("bus path empty or too long");
  const int lfd = socket(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (lfd < 0) return usage_error(std::string("socket(AF_UNIX, SOCK_SEQPACKET): ") + strerror(errno));
  addr.sun_family = AF_UNIX;
  std::memcpy(addr.sun_path, path.data(), path.size());
  unlink(path.c_str());
  if (bind(lfd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) < 0 || listen(lfd, 16) < 0) {
    return usage_error("bind/listen(" + path + "): " + strerror(errno));
  }
  install_signals();
  std::fprintf(stdout, "{\"event\":\"bus_ready\",\"path\":\"%s\",\"pid\":%d}\n", path.c_str(), getpid());
  std::fflush(stdout);
  apace::Rng rng(static_cast<std::uint64_t>(seed));
  constexpr int kMaxPeers = 32;
  std::vector<int> peers;
  std::vector<Pending> queue;  // delayed frames, in release order (constant delay)
  queue.reserve(4096);
  std::uint64_t forwarded = 0, dropped = 0, overflow = 0, frames = 0;
  const std::int64_t t_end = duration > 0 ? mono_us() + static_cast<std::int64_t>(duration * 1e6) : 0;
  const auto delay_us = static_cast<std::int64_t>(delay_ms * 1000.0);
  auto forward = [&](int from, const std::uint8_t* rec) {
    for (int p : peers) {
      if (p == from) continue;
      if (send(p, rec, dr::kRecordSize, MSG_DONTWAIT | MSG_NOSIGNAL) == dr::kRecordSize) ++forwarded;
      else ++overflow;  // a peer that does not read loses frames, like a full RX FIFO
    }
  };
  while (!g_stop) {
    const std::int64_t now = mono_us();
    if (t_end && now >= t_end) break;
    std::size_t released = 0;
    while (released < queue.size() && queue[released].release_us <= now) {
      forward(queue[released].from, queue[released].rec);
      ++released;
    }
    if (released) queue.erase(queue.begin(), queue.begin() + static_cast<long>(released));
    std::vector<pollfd> fds;
    fds.push_back({lfd, POLLIN, 0});
    for (int p : peers) fds.push_back({p, POLLIN, 0});
    int timeout_ms = 100;
    if (!queue.empty()) {
      timeout_ms = static_cast<int>(std::max<std::int64_t>(0, (queue.front().release_us - now) / 1000));
    }
    if (poll(fds.data(), fds.size(), timeout_ms) < 0) {
      if (errno == EINTR) continue;
      std::cerr << "apace-can: poll: " << strerror(errno) << "\n";
      return 1;
    }
    if (fds[0].revents & POLLIN) {
      const int c = accept4(lfd, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (c >= 0) {
        if (static_cast<int>(peers.size()) >= kMaxPeers) close(c);
        else peers.push_back(c);
      }
    }
    std::vector<int> gone;
    for (std::size_t i = 1; i < fds.size(); ++i) {
      if (!(fds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      for (int k = 0; k < 64; ++k) {
        std::uint8_t rec[dr::kRecordSize + 8];
        const ssize_t r = recv(fds[i].fd, rec, sizeof(rec), MSG_DONTWAIT);
        if (r == 0 || (r < 0 && errno != EAGAIN && errno != EINTR)) {
          gone.push_back(fds[i].fd);
          break;
        }
        if (r < 0) break;
        if (r != dr::kRecordSize) continue;  // not a canfd_frame record
        ++frames;
        if (drop > 0 && rng.uniform01() < drop) {
          ++dropped;
          continue;
        }
        if (delay_us > 0) {
          if (queue.size() >= 4096) {
            ++overflow;
            continue;
          }
          Pending pd{now + delay_us, fds[i].fd, {}};
          std::memcpy(pd.rec, rec, dr::kRecordSize);
          queue.push_back(pd);
        } else {
          forward(fds[i].fd, rec);
        }
      }
    }
    for (int g : gone) {
      close(g);
      peers.erase(std::remove(peers.begin(), peers.end(), g), peers.end());
    }
  }
  for (int p : peers) close(p);
  close(lfd);
  unlink(path.c_str());
  std::fprintf(stdout, "{\"event\":\"bus_done\",\"frames\":%llu,\"forwarded\":%llu,\"dropped\":%llu,\"overflow\":%llu}\n",
               static_cast<unsigned long long>(frames), static_cast<unsigned long long>(forwarded),
               static_cast<unsigned long long>(dropped), static_cast<unsigned long long>(overflow));
  return 0;
}

// ---------------------------------------------------------------------------- helpers
apace::Result<dr::CanSocket> open_iface(const std::string& iface) {
  auto s = dr::CanSocket::open(iface);
  return s;
}

// Waits up to timeout_ms for the socket to become readable (tools only; the link never waits).
void wait_readable(int fd, int timeout_ms) {
  pollfd p{fd, POLLIN, 0};
  poll(&p, 1, timeout_ms);
}

// ---------------------------------------------------------------------------- dump / record
int cmd_dump_or_record(const std::vector<std::string>& pos, Options& o, bool record) {
  if (record ? pos.size() != 3 : pos.size() != 2) {
    return usage_error(record ? "usage: apace-can record IFACE FILE" : "usage: apace-can dump IFACE");
  }
  const double duration = o.get("--duration", 0.0, 0.0, 1e7);
  const double count = o.get("--count", 0.0, 0.0, 1e12);
  const auto subject = static_cast<std::uint16_t>(o.get("--setpoint-subject", cy::kDefaultSetpointSubjectId, 0, 8191));
  if (!o.error.empty()) return usage_error(o.error);
  const std::string log_iface = o.args->get("--log-iface").value_or("can0");
  auto sock = open_iface(pos[1]);
  if (!sock) return usage_error(sock.error().message);
  std::ofstream file;
  if (record) {
    file.open(pos[2]);
    if (!file) return usage_error("cannot write '" + pos[2] + "'");
  }
  cy::Reassembler rx;
  if (auto st = rx.configure(decoder_config(subject)); !st) return usage_error(st.error().message);
  install_signals();
  const std::int64_t t_end = duration > 0 ? mono_us() + static_cast<std::int64_t>(duration * 1e6) : 0;
  std::uint64_t n = 0, bus_errors = 0;
  while (!g_stop && !(t_end && mono_us() >= t_end) && !(count > 0 && static_cast<double>(n) >= count)) {
    CanFrame f;
    const dr::IoResult r = sock->receive(&f);
    if (r.kind == dr::IoKind::kWouldBlock) {
      wait_readable(sock->fd(), 50);
      continue;
    }
    if (r.kind == dr::IoKind::kClosed) break;
    if (r.kind == dr::IoKind::kError) {
      std::cerr << "apace-can: receive: " << dr::errno_text(r.err) << "\n";
      return 1;
    }
    if (r.kind == dr::IoKind::kBusError || r.kind == dr::IoKind::kBusOff) {
      ++bus_errors;
      if (!record) std::cout << "error frame: " << dr::io_kind_name(r.kind) << "\n";
      continue;
    }
    if (r.kind != dr::IoKind::kOk) continue;
    ++n;
    const std::string line = frame_line(f, log_iface);
    if (record) {
      file << line << "\n";
      file.flush();
      continue;
    }
    std::cout << line << "\n";
    cy::Transfer t;
    const cy::RxEvent e = rx.accept(f, &t);
    if (e == cy::RxEvent::kTransfer) std::cout << "  " << describe(t, subject) << "\n";
    else if (e != cy::RxEvent::kIncomplete) std::cout << "  frame " << cy::rx_event_name(e) << "\n";
    std::cout.flush();
  }
  if (record) std::cout << "{\"event\":\"record_done\",\"frames\":" << n << ",\"bus_errors\":" << bus_errors << "}\n";
  return 0;
}

// ---------------------------------------------------------------------------- decode / replay
struct LogLine {
  int number;
  cy::CandumpRecord rec;
};

// Reads a candump log; malformed lines reported on stderr with line numbers.
bool read_log(const std::string& path, std::vector<LogLine>* out, int* malformed) {
  std::ifstream in(path);
  if (!in) return false;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    LogLine l{number, {}};
    const char* why = "";
    if (!cy::parse_candump_line(line, &l.rec, &why)) {
      std::cerr << path << ":" << number << ": malformed line: " << why << "\n";
      ++*malformed;
      continue;
    }
    out->push_back(l);
  }
  return true;
}

int cmd_decode(const std::vector<std::string>& pos, Options& o) {
  if (pos.size() != 2) return usage_error("usage: apace-can decode FILE");
  const auto subject = static_cast<std::uint16_t>(o.get("--setpoint-subject", cy::kDefaultSetpointSubjectId, 0, 8191));
  if (!o.error.empty()) return usage_error(o.error);
  std::vector<LogLine> lines;
  int malformed = 0;
  if (!read_log(pos[1], &lines, &malformed)) return usage_error("cannot read '" + pos[1] + "'");
  cy::Reassembler rx;
  if (auto st = rx.configure(decoder_config(subject)); !st) return usage_error(st.error().message);
  int rejected = 0;
  std::uint64_t transfers = 0, heartbeats = 0, setpoints = 0, out_of_sequence = 0;
  for (const auto& l : lines) {
    cy::Transfer t;
    const cy::RxEvent e = rx.accept(l.rec.frame, &t);
    if (e == cy::RxEvent::kTransfer) {
      ++transfers;
      const std::string d = describe(t, subject);
      if (d.find("MALFORMED") != std::string::npos) {
        std::cerr << pos[1] << ":" << l.number << ": malformed message payload\n";
        ++rejected;
      }
      heartbeats += t.id.subject_id == cy::kHeartbeatSubjectId;
      setpoints += t.id.subject_id == subject;
      std::cout << d << "\n";
    } else if (e == cy::RxEvent::kMalformed || e == cy::RxEvent::kCrcError) {
      std::cerr << pos[1] << ":" << l.number << ": frame rejected: " << cy::rx_event_name(e) << "\n";
      ++rejected;
    } else if (e == cy::RxEvent::kUnexpected) {
      // Not malformed: a log that starts inside a transfer, or frames lost on the bus.
      std::cerr << pos[1] << ":" << l.number << ": note: frame out of sequence (transfer start not seen)\n";
      ++out_of_sequence;
    }
  }
  std::cout << "{\"lines\":" << lines.size() + static_cast<std::size_t>(malformed) << ",\"frames\":" << lines.size()
            << ",\"transfers\":" << transfers << ",\"heartbeats\":" << heartbeats << ",\"setpoints\":" << setpoints
            << ",\"malformed_lines\":" << malformed << ",\"rejected_frames\":" << rejected
            << ",\"out_of_sequence_frames\":" << out_of_sequence << "}\n";
  return (malformed || rejected) ? 1 : 0;
}

int cmd_replay(const std::vector<std::string>& pos, Options& o) {
  if (pos.size() != 3) return usage_error("usage: apace-can replay FILE IFACE");
  std::vector<LogLine> lines;
  int malformed = 0;
  if (!read_log(pos[1], &lines, &malformed)) return usage_error("cannot read '" + pos[1] + "'");
  auto sock = open_iface(pos[2]);
  if (!sock) return usage_error(sock.error().message);
  install_signals();
  const bool fast = o.args->has("--fast");
  const std::int64_t t0 = mono_us();
  const std::int64_t log0 = lines.empty() ? 0 : lines.front().rec.frame.timestamp_us;
  std::uint64_t sent = 0, dropped = 0;
  for (const auto& l : lines) {
    if (g_stop) break;
    if (!fast) {
      const std::int64_t due = t0 + (l.rec.frame.timestamp_us - log0);
      const std::int64_t wait = due - mono_us();
      if (wait > 0) usleep(static_cast<useconds_t>(wait));
    }
    dr::IoResult r = sock->send(l.rec.frame);
    for (int retry = 0; r.kind == dr::IoKind::kWouldBlock && retry < 100; ++retry) {
      usleep(1000);
      r = sock->send(l.rec.frame);
    }
    if (r.kind == dr::IoKind::kOk) ++sent;
    else ++dropped;
  }
  std::cout << "{\"event\":\"replay_done\",\"sent\":" << sent << ",\"dropped\":" << dropped
            << ",\"malformed_lines\":" << malformed << "}\n";
  return malformed ? 1 : 0;
}

// ---------------------------------------------------------------------------- sim-autopilot
int cmd_sim_autopilot(const std::vector<std::string>& pos, Options& o) {
  if (pos.size() != 2) return usage_error("usage: apace-can sim-autopilot IFACE");
  const auto node = static_cast<std::uint8_t>(o.get("--node-id", 1, 0, 127));
  const auto subject = static_cast<std::uint16_t>(o.get("--setpoint-subject", cy::kDefaultSetpointSubjectId, 0, 8191));
  const double duration = o.get("--duration", 0.0, 0.0, 1e7);
  if (!o.error.empty()) return usage_error(o.error);
  auto sock = open_iface(pos[1]);
  if (!sock) return usage_error(sock.error().message);
  cy::Reassembler rx;
  if (auto st = rx.configure(decoder_config(subject)); !st) return usage_error(st.error().message);
  install_signals();
  // The autopilot's clock: microseconds since its start (plus 1, never 0), i.e. the local
  // CLOCK_MONOTONIC minus clock_origin_mono_us. It is the time master (uavcan.time.Synchronization).
  const std::int64_t t0 = mono_us() - 1;
  std::fprintf(stdout, "{\"event\":\"autopilot_ready\",\"node_id\":%u,\"pid\":%d,\"clock_origin_mono_us\":%lld}\n",
               node, getpid(), static_cast<long long>(t0));
  std::fflush(stdout);
  std::uint8_t sync_tid = 0;
  std::int64_t prev_sync_tx = 0;  // autopilot clock of the previous synchronization message
  const std::int64_t t_end = duration > 0 ? t0 + static_cast<std::int64_t>(duration * 1e6) : 0;
  std::int64_t next_hb = t0;
  std::uint8_t hb_tid = 0;
  std::uint64_t setpoints = 0, peer_heartbeats = 0, bad = 0;
  cy::SetpointNed last{};
  std::int64_t last_ts_error_us = 0;
  while (!g_stop && !(t_end && mono_us() >= t_end)) {
    const std::int64_t now = mono_us();
    if (now >= next_hb) {
      cy::Heartbeat hb;
      hb.uptime_s = static_cast<std::uint32_t>((now - t0) / 1'000'000);
      hb.mode = cy::Mode::kOperational;
      std::uint8_t buf[cy::kHeartbeatSize];
      cy::serialize(hb, buf, sizeof(buf));
      CanFrame frames[2];
      cy::MessageId id{4, cy::kHeartbeatSubjectId, node, false};
      const std::size_t n = cy::encode_transfer(id, hb_tid, buf, sizeof(buf), cy::kMtuFd, frames, 2);
      hb_tid = static_cast<std::uint8_t>((hb_tid + 1) % 32);
      for (std::size_t k = 0; k < n; ++k) (void)sock->send(frames[k]);
      // Time synchronization: the time of the previous publication (0 if more than 1 s ago).
      cy::TimeSync ts;
      const std::int64_t ap_now = mono_us() - t0;
      ts.previous_transmission_timestamp_us =
          (prev_sync_tx > 0 && ap_now - prev_sync_tx <= 1'100'000) ? static_cast<std::uint64_t>(prev_sync_tx) : 0;
      std::uint8_t sbuf[cy::kTimeSyncSize];
      cy::serialize(ts, sbuf, sizeof(sbuf));
      cy::MessageId sid{1, cy::kTimeSyncSubjectId, node, false};
      const std::size_t sn = cy::encode_transfer(sid, sync_tid, sbuf, sizeof(sbuf), cy::kMtuFd, frames, 2);
      sync_tid = static_cast<std::uint8_t>((sync_tid + 1) % 32);
      prev_sync_tx = mono_us() - t0;  // just before it goes to the bus
      for (std::size_t k = 0; k < sn; ++k) (void)sock->send(frames[k]);
      next_hb += 1'000'000;
    }
    CanFrame f;
    const dr::IoResult r = sock->receive(&f);
    if (r.kind == dr::IoKind::kWouldBlock) {
      const auto ms = std::max<std::int64_t>(1, std::min<std::int64_t>(50, (next_hb - mono_us()) / 1000));
      wait_readable(sock->fd(), static_cast<int>(ms));
      continue;
    }
    if (r.kind == dr::IoKind::kClosed) break;
    if (r.kind != dr::IoKind::kOk) continue;
    cy::Transfer t;
    const cy::RxEvent e = rx.accept(f, &t);
    if (e == cy::RxEvent::kMalformed || e == cy::RxEvent::kCrcError) ++bad;
    if (e != cy::RxEvent::kTransfer) continue;
    if (t.id.subject_id == cy::kTimeSyncSubjectId) {
      continue;
    } else if (t.id.subject_id == cy::kHeartbeatSubjectId) {
      ++peer_heartbeats;
    } else if (t.id.subject_id == subject) {
      cy::SetpointNed sp;
      if (!cy::deserialize(t.payload, t.size, &sp)) {
        ++bad;
        continue;
      }
      if (setpoints == 0) {
        std::fprintf(stdout, "{\"event\":\"first_setpoint\",\"seq\":%u,\"position_ned_m\":[%.3f,%.3f,%.3f],\"yaw_ned_rad\":%.4f}\n",
                     sp.sequence, sp.position_ned_m[0], sp.position_ned_m[1], sp.position_ned_m[2], sp.yaw_ned_rad);
        std::fflush(stdout);
      }
      ++setpoints;
      last = sp;
      // How far the setpoint's timestamp is from the autopilot's clock now (small once the
      // link knows the clock offset; the link's own clock before).
      last_ts_error_us = (mono_us() - t0) - static_cast<std::int64_t>(sp.timestamp_us);
    }
  }
  std::fprintf(stdout,
               "{\"event\":\"autopilot_done\",\"setpoints\":%llu,\"last_seq\":%u,\"peer_heartbeats\":%llu,"
               "\"malformed\":%llu,\"last_timestamp_error_us\":%lld,\"last_position_ned_m\":[%.3f,%.3f,%.3f]}\n",
               static_cast<unsigned long long>(setpoints), last.sequence,
               static_cast<unsigned long long>(peer_heartbeats), static_cast<unsigned long long>(bad),
               static_cast<long long>(last_ts_error_us), last.position_ned_m[0], last.position_ned_m[1], last.position_ned_m[2]);
  return 0;
}

// ---------------------------------------------------------------------------- link
int cmd_link(const std::vector<std::string>& pos, Options& o) {
  if (pos.size() != 2) return usage_error("usage: apace-can link IFACE");
  dr::CyphalLinkConfig cfg;
  cfg.iface = pos[1];
  const double rate = o.get("--rate", 100.0, 1.0, 1000.0);
  const double duration = o.get("--duration", 10.0, 0.0, 1e7);
  cfg.local_node_id = static_cast<std::uint8_t>(o.get("--node-id", 42, 0, 127));
  cfg.autopilot_node_id = static_cast<std::uint8_t>(o.get("--autopilot-node-id", 1, 0, 127));
  cfg.setpoint_subject_id = static_cast<std::uint16_t>(o.get("--setpoint-subject", cy::kDefaultSetpointSubjectId, 0, 8191));
  cfg.mtu = static_cast<int>(o.get("--mtu", 64, 8, 64));
  if (!o.error.empty()) return usage_error(o.error);
  const bool until_lost = o.args->has("--until-lost");
  dr::CyphalLink link;
  const std::int64_t t0 = mono_us();
  if (auto st = link.configure(cfg, t0); !st) return usage_error(st.error().message);
  install_signals();
  const auto period = static_cast<std::int64_t>(1e6 / rate);
  const std::int64_t t_end = t0 + static_cast<std::int64_t>(duration * 1e6);
  dr::LinkState last_state = dr::LinkState::kWaiting;
  std::fprintf(stdout, "{\"event\":\"link_ready\",\"pid\":%d,\"mono_us\":%lld}\n", getpid(), static_cast<long long>(t0));
  std::fflush(stdout);
  std::int64_t next = t0;
  std::uint64_t send_fail = 0;
  int exit_code = 0;
  while (!g_stop) {
    const std::int64_t now = mono_us();
    if (now >= t_end) break;
    if (now >= next) {
      // A 3 m circle at 2 m altitude, 0.2 rad/s, facing along the path (ENU).
      const double t = static_cast<double>(now - t0) * 1e-6, w = 0.2, r = 3.0;
      dr::SetpointEnu sp;
      sp.time_us = now;
      sp.position_enu_m = {r * std::cos(w * t), r * std::sin(w * t), 2.0};
      sp.velocity_enu_mps = {-r * w * std::sin(w * t), r * w * std::cos(w * t), 0.0};
      sp.acceleration_enu_mps2 = {-r * w * w * std::cos(w * t), -r * w * w * std::sin(w * t), 0.0};
      sp.yaw_enu_rad = w * t + M_PI / 2;
      sp.yaw_rate_enu_radps = w;
      if (link.send_setpoint(sp, now) != dr::SendResult::kOk) ++send_fail;
      next += period;
      if (next <= now) next = now + period;
    }
    link.poll(now);
    const dr::LinkHealth h = link.health(now);
    if (h.state != last_state) {
      std::fprintf(stdout, "{\"event\":\"state\",\"state\":\"%s\",\"mono_us\":%lld,\"heartbeat_age_us\":%lld}\n",
                   dr::link_state_name(h.state), static_cast<long long>(now),
                   static_cast<long long>(h.heartbeat_age_us));
      std::fflush(stdout);
      last_state = h.state;
      if (until_lost && h.state == dr::LinkState::kLost) break;
    }
    const std::int64_t sleep_us = std::min<std::int64_t>(next - mono_us(), 2000);
    if (sleep_us > 0) usleep(static_cast<useconds_t>(sleep_us));
  }
  const dr::LinkHealth h = link.health(mono_us());
  const auto& c = h.counters;
  std::fprintf(stdout,
               "{\"event\":\"link_done\",\"state\":\"%s\",\"sent_frames\":%llu,\"sent_transfers\":%llu,"
               "\"received_frames\":%llu,\"received_transfers\":%llu,\"dropped\":%llu,\"malformed\":%llu,"
               "\"bus_errors\":%llu,\"send_failures\":%llu,\"autopilot_uptime_s\":%u,\"time_offset_valid\":%s,\"time_offset_us\":%lld}\n",
               dr::link_state_name(h.state), static_cast<unsigned long long>(c.sent_frames),
               static_cast<unsigned long long>(c.sent_transfers), static_cast<unsigned long long>(c.received_frames),
               static_cast<unsigned long long>(c.received_transfers), static_cast<unsigned long long>(c.dropped),
               static_cast<unsigned long long>(c.malformed), static_cast<unsigned long long>(c.bus_errors),
               static_cast<unsigned long long>(send_fail), link.autopilot().heartbeat.uptime_s,
               h.time_offset_valid ? "true" : "false", static_cast<long long>(h.time_offset_us));
  return exit_code;
}

}  // namespace

int main(int argc, char** argv) {
  apace::CliSpec spec;
  spec.program = "apace-can";
  spec.usage = kUsage;
  spec.with_value = {"--drop", "--delay-ms", "--seed", "--duration", "--count", "--setpoint-subject", "--log-iface",
                     "--node-id", "--autopilot-node-id", "--rate", "--mtu"};
  spec.flags = {"--fast", "--until-lost"};
  int code = 0;
  auto args = apace::parse_cli(argc, argv, spec, &code);
  if (!args) return code;
  if (args->positional.empty()) return usage_error("missing COMMAND (see --help)");
  Options o{&*args, {}};
  const std::string& cmd = args->positional[0];
  if (cmd == "bus") return cmd_bus(args->positional, o);
  if (cmd == "dump") return cmd_dump_or_record(args->positional, o, false);
  if (cmd == "record") return cmd_dump_or_record(args->positional, o, true);
  if (cmd == "replay") return cmd_replay(args->positional, o);
  if (cmd == "decode") return cmd_decode(args->positional, o);
  if (cmd == "sim-autopilot") return cmd_sim_autopilot(args->positional, o);
  if (cmd == "link") return cmd_link(args->positional, o);
  return usage_error("unknown command '" + cmd + "' (see --help)");
}

#include "apace/rt/shm_probe.hpp"

#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstring>

#include "apace/rt/syscall.hpp"

namespace apace::rt {

RoudiProbe probe_roudi(const std::string& socket_path, const std::string& mgmt_shm_path) {
  RoudiProbe p;
  struct stat sock_st {};
  if (stat(socket_path.c_str(), &sock_st) != 0 || !S_ISSOCK(sock_st.st_mode)) {
    p.detail = "no RouDi socket at " + socket_path;
    return p;
  }
  struct stat shm_st {};
  if (stat(mgmt_shm_path.c_str(), &shm_st) != 0) {
    p.detail = "no iceoryx management segment at " + mgmt_shm_path;
    return p;
  }
  // A stale socket file (RouDi killed hard) refuses connections.
  auto fd = sys_call("socket", [] { return ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0); });
  if (!fd) {
    p.detail = fd.error().text();
    return p;
  }
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, socket_path.c_str(), sizeof(addr.sun_path) - 1);
  auto c = sys_call("connect", [&] { return ::connect(*fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr); });
  ::close(*fd);
  if (!c) {
    p.detail = "RouDi socket " + socket_path + " does not accept connections (" + c.error().text() + ")";
    return p;
  }
  p.running = true;
  const uid_t me = geteuid();
  p.same_user = sock_st.st_uid == me && shm_st.st_uid == me;
  if (!p.same_user)
    p.detail = "RouDi runs as uid " + std::to_string(sock_st.st_uid) + ", this process as uid " + std::to_string(me);
  return p;
}

TransportChoice choose_transport(bool want_shm, const std::string& udp_config, const std::string& shm_config,
                                 const RoudiProbe& probe) {
  TransportChoice t;
  t.config_file = udp_config;
  if (!want_shm) return t;
  if (!probe.running) {
    t.warning = "shared memory requested but RouDi is not running (" + probe.detail + "): using UDP";
    return t;
  }
  if (!probe.same_user) {
    t.warning = "shared memory requested but " + probe.detail + ": using UDP";
    return t;
  }
  t.shared_memory = true;
  t.config_file = shm_config;
  return t;
}

}  // namespace apace::rt

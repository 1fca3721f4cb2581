#pragma once
// Probing for iceoryx's RouDi before a participant is created: with shared memory enabled
// and no RouDi, Cyclone 0.10 blocks ~60 s in participant creation and then aborts. RouDi
// (iceoryx 2.0) listens on the Unix socket /tmp/roudi (IPC channel "roudi") and owns the
// shared-memory segment /dev/shm/iceoryx_mgmt; both must exist, the socket must accept a
// connection, and both must belong to this user (RouDi and its clients run as one user).
#include <string>

namespace apace::rt {

struct RoudiProbe {
  bool running = false;
  bool same_user = false;
  std::string detail;  // why not, for the one warning line
};

RoudiProbe probe_roudi(const std::string& socket_path = "/tmp/roudi",
                       const std::string& mgmt_shm_path = "/dev/shm/iceoryx_mgmt");

// Which Cyclone configuration to use: the SHM one when wanted and RouDi is usable, else the
// UDP one with a warning (written to `warning`, empty when none).
struct TransportChoice {
  bool shared_memory = false;
  std::string config_file;
  std::string warning;
};
TransportChoice choose_transport(bool want_shm, const std::string& udp_config, const std::string& shm_config,
                                 const RoudiProbe& probe);

}  // namespace apace::rt

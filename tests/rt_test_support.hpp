#pragma once
// Helpers for rt/ tests: a DDS domain id of their own (tests run in parallel, and other
// checkouts may run theirs on the same machine) and the loopback Cyclone configuration.
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstdint>
#include <map>
#include <string>

namespace apace::rt::testing {

// A DDS domain id of this test's own, 100..229: the first free one from a start that the
// process id and `salt` pick, held by an exclusive flock on /tmp/apace-test-domain-N.lock
// until the test process exits (the descriptor is close-on-exec, so the processes a test
// starts do not hold it). Two tests running at once therefore never share a domain (a
// hash of the process id alone collided now and then, and a lock-step conductor then
// stepped another test's processes). The same salt gives the same domain within a test.
inline std::uint32_t test_domain(std::uint32_t salt = 0) {
  static std::map<std::uint32_t, std::uint32_t> taken;  // salt -> domain
  if (const auto it = taken.find(salt); it != taken.end()) return it->second;
  const std::uint32_t start = (static_cast<std::uint32_t>(getpid()) * 7u + salt) % 130u;
  for (std::uint32_t i = 0; i < 130u; ++i) {
    const std::uint32_t domain = 100u + (start + i) % 130u;
    bool mine = false;
    for (const auto& [s, d] : taken) mine = mine || d == domain;
    if (mine) continue;
    const std::string path = "/tmp/apace-test-domain-" + std::to_string(domain) + ".lock";
    const int fd = ::open(path.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0666);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {  // kept open: the lock lasts as long as this process
      taken[salt] = domain;
      return domain;
    }
    ::close(fd);
  }
  return 100u + start;  // every domain in use: share one rather than fail
}
inline std::string udp_config() { return std::string(APACE_SOURCE_DIR) + "/config/cyclonedds.xml"; }
inline std::string shm_config() { return std::string(APACE_SOURCE_DIR) + "/config/cyclonedds-shm.xml"; }

}  // namespace apace::rt::testing

#pragma once
// Helpers for rt/ tests: a DDS domain id of their own (tests run in parallel, and other
// checkouts may run theirs on the same machine) and the loopback Cyclone configuration.
#include <unistd.h>

#include <cstdint>
#include <string>

namespace apace::rt::testing {

// Domain ids 100..229 by process id: separate ctest cases are separate processes.
inline std::uint32_t test_domain(std::uint32_t salt = 0) {
  return 100u + static_cast<std::uint32_t>((static_cast<std::uint32_t>(getpid()) * 7u + salt) % 130u);
}
inline std::string udp_config() { return std::string(APACE_SOURCE_DIR) + "/config/cyclonedds.xml"; }
inline std::string shm_config() { return std::string(APACE_SOURCE_DIR) + "/config/cyclonedds-shm.xml"; }

}  // namespace apace::rt::testing

#include "apace/rt/syscall.hpp"

#include <cstring>

namespace apace::rt {

std::string SysError::text() const {
  char buf[128];
  // GNU strerror_r returns the message pointer (may or may not use buf).
  const char* msg = strerror_r(err, buf, sizeof buf);
  return std::string(call) + ": " + msg;
}

}  // namespace apace::rt

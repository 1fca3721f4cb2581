#pragma once
// One wrapper for system calls: retries on EINTR and turns -1/errno into an expected-style
// result carrying errno and the call's name. strerror text is looked up only when asked
// (SysError::text()), so the run path never formats strings.
#include <cerrno>
#include <string>

#include "apace/core/expected.hpp"

namespace apace::rt {

struct SysError {
  int err = 0;              // errno
  const char* call = "";    // e.g. "clock_nanosleep"
  std::string text() const; // "clock_nanosleep: Operation not permitted"
};
template <class T>
using SysResult = Expected<T, SysError>;

// Calls f() until it does not fail with EINTR. f returns an integral; -1 means failure with
// errno (POSIX style).
template <class F>
auto sys_call(const char* name, F&& f) noexcept -> SysResult<decltype(f())> {
  for (;;) {
    const auto r = f();
    if (r != -1) return r;
    if (errno == EINTR) continue;
    return Unexpected<SysError>{SysError{errno, name}};
  }
}

// For calls that return an error number instead of setting errno (pthread_*, clock_nanosleep).
template <class F>
SysResult<int> sys_call_rc(const char* name, F&& f) noexcept {
  for (;;) {
    const int rc = f();
    if (rc == 0) return 0;
    if (rc == EINTR) continue;
    return Unexpected<SysError>{SysError{rc, name}};
  }
}

}  // namespace apace::rt

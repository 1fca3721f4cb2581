#pragma once
// The system calls a V4L2 capture makes, behind one seam: the kernel's (kernel_v4l2_syscalls())
// in flight, a test's emulated device where the machine has no camera. Every call keeps the
// POSIX contract: -1 (MAP_FAILED for mmap) with errno set on failure.
#include <poll.h>
#include <sys/types.h>

#include <cstddef>

namespace apace::rt {

class V4l2Syscalls {
 public:
  virtual ~V4l2Syscalls() = default;
  virtual int open(const char* path, int flags) noexcept = 0;
  virtual int close(int fd) noexcept = 0;
  virtual int ioctl(int fd, unsigned long request, void* arg) noexcept = 0;
  virtual void* mmap(std::size_t length, int prot, int flags, int fd, off_t offset) noexcept = 0;
  virtual int munmap(void* addr, std::size_t length) noexcept = 0;
  virtual int poll(pollfd* fds, nfds_t count, int timeout_ms) noexcept = 0;
};

// open(2), close(2), ioctl(2), mmap(2), munmap(2), poll(2).
V4l2Syscalls& kernel_v4l2_syscalls() noexcept;

}  // namespace apace::rt

// The kernel behind the V4L2 seam.
#include "apace/rt/v4l2_syscalls.hpp"

#include <fcntl.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

namespace apace::rt {

namespace {
class KernelV4l2Syscalls final : public V4l2Syscalls {
 public:
  int open(const char* path, int flags) noexcept override { return ::open(path, flags); }
  int close(int fd) noexcept override { return ::close(fd); }
  int ioctl(int fd, unsigned long request, void* arg) noexcept override { return ::ioctl(fd, request, arg); }
  void* mmap(std::size_t length, int prot, int flags, int fd, off_t offset) noexcept override {
    return ::mmap(nullptr, length, prot, flags, fd, offset);
  }
  int munmap(void* addr, std::size_t length) noexcept override { return ::munmap(addr, length); }
  int poll(pollfd* fds, nfds_t count, int timeout_ms) noexcept override { return ::poll(fds, count, timeout_ms); }
};
}  // namespace

V4l2Syscalls& kernel_v4l2_syscalls() noexcept {
  static KernelV4l2Syscalls kernel;
  return kernel;
}

}  // namespace apace::rt

#include "apace/drivers/can_socket.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace apace::drivers {
namespace {

static_assert(sizeof(canfd_frame) == kRecordSize, "canfd_frame layout");

std::int64_t realtime_us() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000 + ts.tv_nsec / 1000;
}

std::string sys_error(const std::string& what, int err) { return what + ": " + errno_text(err); }

}  // namespace

const char* io_kind_name(IoKind k) noexcept {
  switch (k) {
    case IoKind::kOk: return "ok";
    case IoKind::kWouldBlock: return "would_block";
    case IoKind::kBusError: return "bus_error";
    case IoKind::kBusOff: return "bus_off";
    case IoKind::kIgnored: return "ignored";
    case IoKind::kClosed: return "closed";
    case IoKind::kError: return "error";
  }
  return "unknown";
}

const char* errno_text(int err) noexcept {
  // strerrordesc_np: static text, no locale, no allocation (glibc >= 2.32).
  const char* t = ::strerrordesc_np(err);
  return t != nullptr ? t : "unknown error";
}

CanSocket::CanSocket(CanSocket&& o) noexcept : fd_(o.fd_), virtual_(o.virtual_) { o.fd_ = -1; }
CanSocket& CanSocket::operator=(CanSocket&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = o.fd_;
    virtual_ = o.virtual_;
    o.fd_ = -1;
  }
  return *this;
}
CanSocket::~CanSocket() {
  if (fd_ >= 0) ::close(fd_);
}

Result<CanSocket> CanSocket::open(const std::string& iface) {
  CanSocket s;
  if (iface.rfind("unix:", 0) == 0) {
    const std::string path = iface.substr(5);
    sockaddr_un addr{};
    if (path.empty() || path.size() >= sizeof(addr.sun_path)) {
      return make_error(ErrorCode::kInvalidArgument, "virtual bus path '" + path + "' is empty or too long");
    }
    s.fd_ = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (s.fd_ < 0) return make_error(ErrorCode::kIoError, sys_error("socket(AF_UNIX, SOCK_SEQPACKET)", errno));
    addr.sun_family = AF_UNIX;
    std::memcpy(addr.sun_path, path.data(), path.size());
    int rc;
    do {
      rc = ::connect(s.fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
    } while (rc < 0 && errno == EINTR);
    if (rc < 0) {
      return make_error(ErrorCode::kIoError,
                        sys_error("connect(" + path + ") to the virtual bus (is `apace-can bus unix:" + path +
                                      "` running?)",
                                  errno));
    }
    const int one = 1;
    ::setsockopt(s.fd_, SOL_SOCKET, SO_TIMESTAMP, &one, sizeof(one));  // best effort on AF_UNIX
    s.virtual_ = true;
    return s;
  }

  if (iface.empty() || iface.size() >= IFNAMSIZ) {
    return make_error(ErrorCode::kInvalidArgument, "CAN interface name '" + iface + "' is empty or too long");
  }
  s.fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (s.fd_ < 0) {
    const int e = errno;
    if (e == EAFNOSUPPORT || e == EPROTONOSUPPORT) {
      return make_error(ErrorCode::kIoError,
                        sys_error("socket(PF_CAN)", e) +
                            " — the kernel has no CAN support (CONFIG_CAN / can-raw module); "
                            "use unix:PATH with `apace-can bus` for a virtual bus");
    }
    return make_error(ErrorCode::kIoError, sys_error("socket(PF_CAN, SOCK_RAW, CAN_RAW)", e));
  }
  const int one = 1;
  if (::setsockopt(s.fd_, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &one, sizeof(one)) < 0) {
    return make_error(ErrorCode::kIoError,
                      sys_error("setsockopt(CAN_RAW_FD_FRAMES) (kernel without CAN FD support?)", errno));
  }
  const can_err_mask_t err_mask = CAN_ERR_MASK;
  if (::setsockopt(s.fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof(err_mask)) < 0) {
    return make_error(ErrorCode::kIoError, sys_error("setsockopt(CAN_RAW_ERR_FILTER)", errno));
  }
  if (::setsockopt(s.fd_, SOL_SOCKET, SO_TIMESTAMP, &one, sizeof(one)) < 0) {
    return make_error(ErrorCode::kIoError, sys_error("setsockopt(SO_TIMESTAMP)", errno));
  }
  ifreq ifr{};
  std::memcpy(ifr.ifr_name, iface.data(), iface.size());
  if (::ioctl(s.fd_, SIOCGIFINDEX, &ifr) < 0) {
    return make_error(ErrorCode::kIoError, sys_error("CAN interface '" + iface + "' (SIOCGIFINDEX)", errno));
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  if (::bind(s.fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) < 0) {
    return make_error(ErrorCode::kIoError, sys_error("bind(" + iface + ")", errno));
  }
  return s;
}

void frame_to_record(const cyphal::CanFrame& f, std::uint8_t* rec) noexcept {
  canfd_frame c{};
  c.can_id = f.extended ? ((f.id & CAN_EFF_MASK) | CAN_EFF_FLAG) : (f.id & CAN_SFF_MASK);
  c.len = f.len > 64 ? 64 : f.len;
  if (f.fd) c.flags = static_cast<std::uint8_t>(CANFD_FDF | (f.brs ? CANFD_BRS : 0) | (f.esi ? CANFD_ESI : 0));
  std::memcpy(c.data, f.data.data(), c.len);
  std::memcpy(rec, &c, sizeof(c));
}

IoKind classify_error_frame(std::uint32_t can_id, const std::uint8_t* data, std::uint8_t len) noexcept {
  (void)data;
  (void)len;
  if (can_id & CAN_ERR_BUSOFF) return IoKind::kBusOff;
  return IoKind::kBusError;
}

IoKind record_to_frame(const std::uint8_t* rec, long size, bool fdf_marks_fd, cyphal::CanFrame* f) noexcept {
  if (size != CAN_MTU && size != CANFD_MTU) return IoKind::kIgnored;
  canfd_frame c{};
  std::memcpy(&c, rec, static_cast<std::size_t>(size));
  if (c.can_id & CAN_ERR_FLAG) return classify_error_frame(c.can_id, c.data, c.len);
  if (c.can_id & CAN_RTR_FLAG) return IoKind::kIgnored;
  // SocketCAN: the record size tells CAN FD; the virtual bus always carries canfd_frame records
  // and marks FD frames with CANFD_FDF.
  const bool fd = size == CANFD_MTU && (!fdf_marks_fd || (c.flags & CANFD_FDF) != 0);
  f->extended = (c.can_id & CAN_EFF_FLAG) != 0;
  f->id = f->extended ? (c.can_id & CAN_EFF_MASK) : (c.can_id & CAN_SFF_MASK);
  f->fd = fd;
  f->brs = (c.flags & CANFD_BRS) != 0;
  f->esi = (c.flags & CANFD_ESI) != 0;
  if (c.len > (fd ? 64 : 8)) return IoKind::kIgnored;
  f->len = c.len;
  std::memcpy(f->data.data(), c.data, c.len);
  return IoKind::kOk;
}

IoResult CanSocket::send(const cyphal::CanFrame& frame) noexcept {
  if (fd_ < 0) return {IoKind::kError, EBADF};
  std::uint8_t rec[kRecordSize];
  frame_to_record(frame, rec);
  // SocketCAN: classic frames go out as struct can_frame (CAN_MTU bytes).
  const std::size_t n = (!virtual_ && !frame.fd) ? CAN_MTU : CANFD_MTU;
  for (;;) {
    const ssize_t w = ::send(fd_, rec, n, MSG_DONTWAIT | MSG_NOSIGNAL);
    if (w == static_cast<ssize_t>(n)) return {IoKind::kOk, 0};
    if (w < 0 && errno == EINTR) continue;
    if (w < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS)) return {IoKind::kWouldBlock, errno};
    if (w < 0 && (errno == EPIPE || errno == ECONNRESET)) return {IoKind::kClosed, errno};
    return {IoKind::kError, w < 0 ? errno : EIO};
  }
}

IoResult CanSocket::receive(cyphal::CanFrame* frame) noexcept {
  if (fd_ < 0) return {IoKind::kError, EBADF};
  std::uint8_t rec[kRecordSize + 8];
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timeval))];
  iovec iov{rec, sizeof(rec)};
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof(control);
  ssize_t r;
  do {
    r = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
  } while (r < 0 && errno == EINTR);
  if (r < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK) return {IoKind::kWouldBlock, errno};
    if (errno == ECONNRESET) return {IoKind::kClosed, errno};
    return {IoKind::kError, errno};
  }
  if (r == 0 && virtual_) return {IoKind::kClosed, 0};
  std::int64_t ts = -1;
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_TIMESTAMP) {
      timeval tv{};
      std::memcpy(&tv, CMSG_DATA(c), sizeof(tv));
      ts = static_cast<std::int64_t>(tv.tv_sec) * 1'000'000 + tv.tv_usec;
    }
  }
  if ((msg.msg_flags & MSG_TRUNC) != 0) return {IoKind::kIgnored, 0};
  const IoKind k = record_to_frame(rec, r, virtual_, frame);
  frame->timestamp_us = ts >= 0 ? ts : realtime_us();
  return {k, 0};
}

}  // namespace apace::drivers

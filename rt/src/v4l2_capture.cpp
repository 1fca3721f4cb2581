// V4L2 streaming capture over memory-mapped buffers (see v4l2_capture.hpp).
#include "apace/rt/v4l2_capture.hpp"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <utility>

#include "apace/rt/periodic_loop.hpp"
#include "apace/rt/syscall.hpp"

namespace apace::rt {

namespace {
std::string fourcc_text(std::uint32_t f) {
  std::string s(4, ' ');
  for (int i = 0; i < 4; ++i) s[i] = static_cast<char>((f >> (8 * i)) & 0xff);
  return s;
}

Error device_error(const std::string& device, const std::string& what) {
  return Error{ErrorCode::kIoError, "v4l2: " + device + ": " + what};
}

std::uint64_t timeval_ns(const timeval& t) noexcept {
  return static_cast<std::uint64_t>(t.tv_sec) * 1'000'000'000ull + static_cast<std::uint64_t>(t.tv_usec) * 1000ull;
}
}  // namespace

V4l2Capture::V4l2Capture(V4l2Capture&& o) noexcept { *this = std::move(o); }

V4l2Capture& V4l2Capture::operator=(V4l2Capture&& o) noexcept {
  if (this == &o) return *this;
  close();
  sys_ = o.sys_, fd_ = std::exchange(o.fd_, -1), format_ = o.format_;
  bytes_per_line_ = o.bytes_per_line_, frame_bytes_ = o.frame_bytes_, width_px_ = o.width_px_, height_px_ = o.height_px_;
  buffers_ = std::exchange(o.buffers_, {});
  buffer_count_ = std::exchange(o.buffer_count_, 0);
  streaming_ = std::exchange(o.streaming_, false);
  return *this;
}

V4l2Capture::~V4l2Capture() { close(); }

void V4l2Capture::close() noexcept {
  if (fd_ < 0) return;
  if (streaming_) {
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    (void)sys_call("VIDIOC_STREAMOFF", [&] { return sys_->ioctl(fd_, VIDIOC_STREAMOFF, &type); });
    streaming_ = false;
  }
  for (int i = 0; i < buffer_count_; ++i)
    if (buffers_[i].addr != nullptr) sys_->munmap(buffers_[i].addr, buffers_[i].length);
  buffers_ = {};
  buffer_count_ = 0;
  sys_->close(fd_);
  fd_ = -1;
}

Result<V4l2Capture> V4l2Capture::open(V4l2Syscalls& sys, const std::string& device, int frame_width_px, int height_px,
                                      int buffers) {
  if (frame_width_px <= 0 || height_px <= 0 || buffers < 2 || buffers > kMaxBuffers)
    return make_error(ErrorCode::kInvalidArgument, "v4l2: " + device + ": bad frame size or buffer count");
  V4l2Capture cap;
  cap.sys_ = &sys;
  cap.width_px_ = frame_width_px, cap.height_px_ = height_px;
  auto fd = sys_call("open", [&] { return sys.open(device.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC); });
  if (!fd) {
    const std::string why = fd.error().err == ENOENT ? "no such device" : fd.error().text();
    return make_error(ErrorCode::kIoError, "v4l2: cannot open camera " + device + ": " + why);
  }
  cap.fd_ = *fd;
  if (auto n = cap.negotiate(device); !n) return Unexpected<Error>{n.error()};
  if (auto m = cap.map_and_stream(device, buffers); !m) return Unexpected<Error>{m.error()};
  return cap;
}

Result<bool> V4l2Capture::negotiate(const std::string& device) {
  v4l2_capability caps{};
  if (auto q = sys_call("VIDIOC_QUERYCAP", [&] { return sys_->ioctl(fd_, VIDIOC_QUERYCAP, &caps); }); !q)
    return Unexpected<Error>{device_error(device, "not a V4L2 device (" + q.error().text() + ")")};
  const std::uint32_t c = (caps.capabilities & V4L2_CAP_DEVICE_CAPS) ? caps.device_caps : caps.capabilities;
  if (!(c & V4L2_CAP_VIDEO_CAPTURE) || !(c & V4L2_CAP_STREAMING))
    return Unexpected<Error>{device_error(device, "not a streaming video-capture device")};
  v4l2_format fmt{};
  std::uint32_t offered = 0;
  for (const std::uint32_t want : {V4L2_PIX_FMT_GREY, V4L2_PIX_FMT_YUYV}) {
    fmt = v4l2_format{};
    fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    fmt.fmt.pix.width = static_cast<std::uint32_t>(width_px_);
    fmt.fmt.pix.height = static_cast<std::uint32_t>(height_px_);
    fmt.fmt.pix.pixelformat = want;
    fmt.fmt.pix.field = V4L2_FIELD_NONE;
    if (auto s = sys_call("VIDIOC_S_FMT", [&] { return sys_->ioctl(fd_, VIDIOC_S_FMT, &fmt); }); !s)
      return Unexpected<Error>{device_error(device, "format refused (" + s.error().text() + ")")};
    offered = fmt.fmt.pix.pixelformat;  // the driver answers with the nearest format it has
    if (offered == want) break;
  }
  if (offered != V4L2_PIX_FMT_GREY && offered != V4L2_PIX_FMT_YUYV)
    return Unexpected<Error>{device_error(device, "offers pixel format '" + fourcc_text(offered) +
                                                      "', apace-vio reads GREY or YUYV")};
  format_ = offered == V4L2_PIX_FMT_GREY ? V4l2Format::kGrey : V4l2Format::kYuyv;
  if (static_cast<int>(fmt.fmt.pix.width) != width_px_ || static_cast<int>(fmt.fmt.pix.height) != height_px_)
    return Unexpected<Error>{device_error(device, "frame is " + std::to_string(fmt.fmt.pix.width) + "x" +
                                                      std::to_string(fmt.fmt.pix.height) + ", expected a side-by-side pair of " +
                                                      std::to_string(width_px_) + "x" + std::to_string(height_px_))};
  const std::size_t bpp = format_ == V4l2Format::kGrey ? 1 : 2;
  bytes_per_line_ = std::max<std::size_t>(fmt.fmt.pix.bytesperline, bpp * static_cast<std::size_t>(width_px_));
  frame_bytes_ = bytes_per_line_ * static_cast<std::size_t>(height_px_ - 1) + bpp * static_cast<std::size_t>(width_px_);
  return true;
}

Result<bool> V4l2Capture::map_and_stream(const std::string& device, int buffers) {
  v4l2_requestbuffers req{};
  req.count = static_cast<std::uint32_t>(buffers);
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (auto r = sys_call("VIDIOC_REQBUFS", [&] { return sys_->ioctl(fd_, VIDIOC_REQBUFS, &req); }); !r)
    return Unexpected<Error>{device_error(device, "no memory-mapped streaming (" + r.error().text() + ")")};
  if (req.count < 2 || req.count > static_cast<std::uint32_t>(kMaxBuffers))
    return Unexpected<Error>{device_error(device, "driver granted " + std::to_string(req.count) + " buffers (2 to " +
                                                      std::to_string(kMaxBuffers) + " needed)")};
  for (std::uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE, b.memory = V4L2_MEMORY_MMAP, b.index = i;
    if (auto q = sys_call("VIDIOC_QUERYBUF", [&] { return sys_->ioctl(fd_, VIDIOC_QUERYBUF, &b); }); !q)
      return Unexpected<Error>{device_error(device, q.error().text())};
    if (b.length < frame_bytes_)
      return Unexpected<Error>{device_error(device, "buffer of " + std::to_string(b.length) + " bytes holds no frame of " +
                                                        std::to_string(frame_bytes_))};
    void* addr = sys_->mmap(b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, static_cast<off_t>(b.m.offset));
    if (addr == MAP_FAILED) return Unexpected<Error>{device_error(device, SysError{errno, "mmap"}.text())};
    buffers_[i] = {addr, b.length};
    buffer_count_ = static_cast<int>(i + 1);
    if (!requeue(i)) return Unexpected<Error>{device_error(device, SysError{errno, "VIDIOC_QBUF"}.text())};
  }
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (auto s = sys_call("VIDIOC_STREAMON", [&] { return sys_->ioctl(fd_, VIDIOC_STREAMON, &type); }); !s)
    return Unexpected<Error>{device_error(device, s.error().text())};
  streaming_ = true;
  return true;
}

bool V4l2Capture::requeue(std::uint32_t index) noexcept {
  if (fd_ < 0 || index >= static_cast<std::uint32_t>(buffer_count_)) return false;
  v4l2_buffer b{};
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE, b.memory = V4L2_MEMORY_MMAP, b.index = index;
  return static_cast<bool>(sys_call("VIDIOC_QBUF", [&] { return sys_->ioctl(fd_, VIDIOC_QBUF, &b); }));
}

V4l2Dequeued V4l2Capture::dequeue() noexcept {
  using Kind = V4l2Dequeued::Kind;
  if (fd_ < 0) return {Kind::kLost, EBADF};
  pollfd p{fd_, POLLIN, 0};
  auto ready = sys_call("poll", [&] { return sys_->poll(&p, 1, 0); });
  if (!ready) return {Kind::kLost, ready.error().err};
  if (*ready == 0) return {Kind::kNone};
  v4l2_buffer b{};
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE, b.memory = V4L2_MEMORY_MMAP;
  auto d = sys_call("VIDIOC_DQBUF", [&] { return sys_->ioctl(fd_, VIDIOC_DQBUF, &b); });
  if (!d) {
    const int err = d.error().err;
    if (err == EAGAIN) return {Kind::kNone};
    return {err == EIO ? Kind::kTransient : Kind::kLost, err};
  }
  if (b.index >= static_cast<std::uint32_t>(buffer_count_)) return {Kind::kLost, EINVAL};
  if ((b.flags & V4L2_BUF_FLAG_ERROR) || b.bytesused < frame_bytes_) {
    if (!requeue(b.index)) return {Kind::kLost, errno};
    return {Kind::kCorrupt};
  }
  V4l2Dequeued out{Kind::kFrame};
  out.data = static_cast<const std::uint8_t*>(buffers_[b.index].addr);
  out.index = b.index;
  out.kernel_stamp = (b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC &&
                     (b.timestamp.tv_sec != 0 || b.timestamp.tv_usec != 0);
  out.stamp_ns = out.kernel_stamp ? timeval_ns(b.timestamp) : monotonic_ns();
  return out;
}

}  // namespace apace::rt

#pragma once
// A V4L2 capture device emulated behind the V4l2Syscalls seam, for a machine without a camera:
// it answers QUERYCAP, S_FMT, REQBUFS, QUERYBUF, QBUF, DQBUF, STREAMON/OFF, mmap and poll as
// the kernel's videobuf2 does for a single-planar capture device, from frames the test queues.
// unplug() makes every call on the open descriptor fail with ENODEV (and open with ENOENT), as
// a USB camera that went away; plug() brings it back.
#include <linux/videodev2.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <deque>
#include <vector>

#include "apace/rt/v4l2_syscalls.hpp"

namespace apace::test {

class EmulatedV4l2Device final : public rt::V4l2Syscalls {
 public:
  struct Frame {
    std::vector<std::uint8_t> bytes;  // bytes_per_line() x height, as the device fills a buffer
    std::uint64_t stamp_ns = 0;       // 0: no timestamp
    std::uint32_t flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
    long bytesused = -1;              // -1: the whole frame
    int dqbuf_errno = 0;              // fail this DQBUF (the frame stays queued)
  };

  EmulatedV4l2Device(std::uint32_t width, std::uint32_t height, std::uint32_t pixelformat, std::uint32_t row_padding = 0)
      : width_(width), height_(height), format_(pixelformat), padding_(row_padding) {}

  std::uint32_t bytes_per_line() const { return width_ * (format_ == V4L2_PIX_FMT_YUYV ? 2 : 1) + padding_; }
  std::size_t frame_bytes() const { return std::size_t{bytes_per_line()} * height_; }
  void push(Frame f) { frames_.push_back(std::move(f)); }
  void unplug() { present_ = false; }
  void plug() { present_ = true; }
  int opens() const { return opens_; }
  int open_descriptors() const { return open_fds_; }
  int mapped() const { return mapped_; }
  int max_poll_timeout_ms() const { return max_poll_timeout_ms_; }
  std::size_t queued_frames() const { return frames_.size(); }

  int open(const char*, int) noexcept override {
    if (!present_) return fail(ENOENT);
    ++opens_, ++open_fds_;
    fd_ = 40 + opens_;
    streaming_ = false, buffers_.clear(), queued_.clear();
    return fd_;
  }
  int close(int fd) noexcept override {
    if (fd != fd_) return fail(EBADF);
    --open_fds_, fd_ = -1;
    return 0;
  }
  void* mmap(std::size_t length, int, int, int fd, off_t offset) noexcept override {
    const auto i = static_cast<std::size_t>(offset) / kStride;
    if (fd != fd_ || !present_ || i >= buffers_.size() || length > buffers_[i].size()) {
      errno = present_ ? EINVAL : ENODEV;
      return MAP_FAILED;
    }
    ++mapped_;
    return buffers_[i].data();
  }
  int munmap(void*, std::size_t) noexcept override { return --mapped_, 0; }
  int poll(pollfd* fds, nfds_t, int timeout_ms) noexcept override {
    if (timeout_ms > max_poll_timeout_ms_) max_poll_timeout_ms_ = timeout_ms;
    fds->revents = 0;
    if (!present_) fds->revents = POLLERR;
    else if (streaming_ && !frames_.empty() && !queued_.empty()) fds->revents = POLLIN;
    return fds->revents != 0 ? 1 : 0;
  }
  int ioctl(int fd, unsigned long request, void* arg) noexcept override {
    if (fd != fd_) return fail(EBADF);
    if (!present_) return fail(ENODEV);
    switch (request) {
      case VIDIOC_QUERYCAP: return querycap(static_cast<v4l2_capability*>(arg));
      case VIDIOC_S_FMT: return set_format(static_cast<v4l2_format*>(arg));
      case VIDIOC_REQBUFS: return request_buffers(static_cast<v4l2_requestbuffers*>(arg));
      case VIDIOC_QUERYBUF: return query_buffer(static_cast<v4l2_buffer*>(arg));
      case VIDIOC_QBUF: return queue(static_cast<v4l2_buffer*>(arg));
      case VIDIOC_DQBUF: return dequeue(static_cast<v4l2_buffer*>(arg));
      case VIDIOC_STREAMON: streaming_ = true; return 0;
      case VIDIOC_STREAMOFF: streaming_ = false, queued_.clear(); return 0;
      default: return fail(ENOTTY);
    }
  }

 private:
  static constexpr std::size_t kStride = 1u << 24;  // mmap offsets: buffer i at i * kStride

  static int fail(int err) noexcept {
    errno = err;
    return -1;
  }
  int querycap(v4l2_capability* c) noexcept {
    *c = v4l2_capability{};
    c->device_caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
    c->capabilities = c->device_caps | V4L2_CAP_DEVICE_CAPS;
    return 0;
  }
  int set_format(v4l2_format* f) noexcept {
    if (f->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || streaming_) return fail(EINVAL);
    f->fmt.pix.width = width_, f->fmt.pix.height = height_, f->fmt.pix.pixelformat = format_;
    f->fmt.pix.bytesperline = bytes_per_line();
    f->fmt.pix.sizeimage = static_cast<std::uint32_t>(frame_bytes());
    return 0;
  }
  int request_buffers(v4l2_requestbuffers* r) noexcept {
    if (r->memory != V4L2_MEMORY_MMAP) return fail(EINVAL);
    r->count = std::min<std::uint32_t>(r->count, 4);
    buffers_.assign(r->count, std::vector<std::uint8_t>(frame_bytes()));
    return 0;
  }
  int query_buffer(v4l2_buffer* b) noexcept {
    if (b->index >= buffers_.size()) return fail(EINVAL);
    b->length = static_cast<std::uint32_t>(frame_bytes());
    b->m.offset = static_cast<std::uint32_t>(b->index * kStride);
    return 0;
  }
  int queue(v4l2_buffer* b) noexcept {
    if (b->index >= buffers_.size()) return fail(EINVAL);
    for (std::uint32_t q : queued_)
      if (q == b->index) return fail(EINVAL);
    queued_.push_back(b->index);
    return 0;
  }
  int dequeue(v4l2_buffer* b) noexcept {
    if (!streaming_ || frames_.empty() || queued_.empty()) return fail(EAGAIN);
    if (const int e = frames_.front().dqbuf_errno; e != 0) {
      frames_.front().dqbuf_errno = 0;
      return fail(e);
    }
    const Frame f = std::move(frames_.front());
    frames_.pop_front();
    b->index = queued_.front();
    queued_.pop_front();
    std::vector<std::uint8_t>& buf = buffers_[b->index];
    std::memcpy(buf.data(), f.bytes.data(), std::min(buf.size(), f.bytes.size()));
    b->bytesused = static_cast<std::uint32_t>(f.bytesused < 0 ? buf.size() : static_cast<std::size_t>(f.bytesused));
    b->flags = f.flags;
    b->timestamp.tv_sec = static_cast<time_t>(f.stamp_ns / 1'000'000'000ull);
    b->timestamp.tv_usec = static_cast<suseconds_t>(f.stamp_ns % 1'000'000'000ull / 1000);
    return 0;
  }

  std::uint32_t width_, height_, format_, padding_;
  bool present_ = true, streaming_ = false;
  int fd_ = -1, opens_ = 0, open_fds_ = 0, mapped_ = 0, max_poll_timeout_ms_ = 0;
  std::vector<std::vector<std::uint8_t>> buffers_;
  std::deque<std::uint32_t> queued_;
  std::deque<Frame> frames_;
};

}  // namespace apace::test

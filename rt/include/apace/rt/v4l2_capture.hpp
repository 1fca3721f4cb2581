#pragma once
// A V4L2 video-capture device streaming through memory-mapped buffers (the kernel's
// VIDIOC_REQBUFS / QBUF / DQBUF cycle), for a stereo camera that delivers both images side by
// side in one frame (left half, right half: the usual UVC stereo format).
//
// open() negotiates the format (8-bit GREY, else YUYV, whose Y bytes are the grey image) at
// twice the image width, maps the buffers and starts streaming; errors name the device and
// the refused step. dequeue() never blocks (poll with a zero timeout) and never allocates:
// it lends one filled buffer until requeue(). Frames are stamped with the kernel's
// CLOCK_MONOTONIC capture time when the driver gives one (V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC),
// else with the dequeue time.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "apace/core/error.hpp"
#include "apace/rt/v4l2_syscalls.hpp"

namespace apace::rt {

enum class V4l2Format : std::uint8_t { kGrey = 0, kYuyv = 1 };

struct V4l2Dequeued {
  enum class Kind : std::uint8_t {
    kFrame = 0,   // a filled buffer: requeue(index) when done with it
    kNone,        // no frame ready
    kCorrupt,     // the driver flagged the buffer (V4L2_BUF_FLAG_ERROR) or it is short: requeued, dropped
    kTransient,   // DQBUF failed with EIO (a signal loss the driver may recover from)
    kLost,        // the device is gone (ENODEV, or any other failure): close and reopen it
  };
  Kind kind = Kind::kNone;
  int err = 0;  // errno for kTransient / kLost
  const std::uint8_t* data = nullptr;
  std::uint32_t index = 0;
  std::uint64_t stamp_ns = 0;
  bool kernel_stamp = false;  // stamp_ns is the driver's CLOCK_MONOTONIC capture time
};

class V4l2Capture {
 public:
  static constexpr int kMaxBuffers = 8;

  V4l2Capture() = default;
  V4l2Capture(const V4l2Capture&) = delete;
  V4l2Capture& operator=(const V4l2Capture&) = delete;
  V4l2Capture(V4l2Capture&& o) noexcept;
  V4l2Capture& operator=(V4l2Capture&& o) noexcept;
  ~V4l2Capture();

  // A frame of frame_width_px x height_px (frame_width_px = 2 x one image for side by side).
  static Result<V4l2Capture> open(V4l2Syscalls& sys, const std::string& device, int frame_width_px, int height_px,
                                  int buffers = 4);

  V4l2Dequeued dequeue() noexcept;
  // Gives buffer `index` back to the driver; false when the driver refused it (the device is gone).
  bool requeue(std::uint32_t index) noexcept;
  // Stops streaming, unmaps and closes (also on destruction). Safe to call twice.
  void close() noexcept;

  bool is_open() const noexcept { return fd_ >= 0; }
  V4l2Format format() const noexcept { return format_; }
  std::size_t bytes_per_line() const noexcept { return bytes_per_line_; }
  int width_px() const noexcept { return width_px_; }
  int height_px() const noexcept { return height_px_; }
  int buffer_count() const noexcept { return buffer_count_; }

 private:
  struct Mapping {
    void* addr = nullptr;
    std::size_t length = 0;
  };
  Result<bool> negotiate(const std::string& device);
  Result<bool> map_and_stream(const std::string& device, int buffers);

  V4l2Syscalls* sys_ = nullptr;
  int fd_ = -1;
  V4l2Format format_ = V4l2Format::kGrey;
  std::size_t bytes_per_line_ = 0, frame_bytes_ = 0;
  int width_px_ = 0, height_px_ = 0;
  std::array<Mapping, kMaxBuffers> buffers_{};
  int buffer_count_ = 0;
  bool streaming_ = false;
};

}  // namespace apace::rt

#pragma once
// Where apace-vio's stereo pairs come from (vio.source in config/rt.yaml):
//   camera_topic  rt/apace/camera/frames from DDS (CameraFrames_: the simulator apace-sim, or
//                 a camera driver); the source for hardware-in-the-loop runs
//   directory     a recorded sequence, replayed at its recorded rate (layout below)
//   v4l2          a V4L2 camera (V4l2Capture: memory-mapped streaming, GREY or YUYV) delivering
//                 the pair side by side in one frame (left half, right half: the usual UVC
//                 stereo format), stamped with the kernel's capture time. A camera that goes
//                 away (ENODEV: unplugged, reset) is closed and reopened every
//                 reopen_period_s; until then the source is down (device_lost())
// Every source delivers 8-bit grey pairs of the calibration's size as the cameras give them
// (raw or rectified: VisualOdometrySource rectifies raw ones), stamped on CLOCK_MONOTONIC.
// Not real-time code: frames are copied into fresh cv::Mats (the estimator
// behind allocates per frame anyway).
//
// Directory layout:
//   DIR/timestamps.txt   one line per frame: "NNNNNN T_S" (the frame's six-digit name and its
//                        time in seconds, strictly increasing); '#' starts a comment
//   DIR/left/NNNNNN.png  left image (any format cv::imread reads; read as grey)
//   DIR/right/NNNNNN.png right image
#include <cstdint>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "apace/core/error.hpp"
#include "apace/rt/dds.hpp"
#include "apace/rt/messages.hpp"
#include "apace/rt/v4l2_syscalls.hpp"

namespace apace::rt {

struct StereoFrame {
  cv::Mat left, right;         // CV_8UC1
  std::uint64_t stamp_ns = 0;  // CLOCK_MONOTONIC of the exposure
};

class StereoFrameSource {
 public:
  virtual ~StereoFrameSource() = default;
  // true: a new pair in `out`; false: none (yet) at now_ns. An error is final (the source
  // cannot deliver any more frames); so is the end of a recorded sequence (finished()).
  virtual Result<bool> next(std::uint64_t now_ns, StereoFrame& out) = 0;
  virtual bool finished() const noexcept { return false; }
  // Frames rejected by the receiver checks (wrong version, size) since start.
  virtual std::uint64_t rejected() const noexcept { return 0; }
  // Down until a lost camera is back (v4l2 only); the counts of what went wrong on the way.
  virtual bool device_lost() const noexcept { return false; }
  struct DeviceCounters {
    std::uint64_t read_errors = 0;    // transient read failures (EIO)
    std::uint64_t device_losses = 0;  // the device went away
    std::uint64_t reopens = 0;        // ... and came back
  };
  virtual DeviceCounters device_counters() const noexcept { return {}; }
  // The DDS reader of the frames (camera_topic only): what a lock-step loop waits on.
  virtual const Reader<msg::CameraFrames>* camera_reader() const noexcept { return nullptr; }
};

// Subscribes rt/apace/camera/frames on `participant` (which must outlive the source).
Result<std::unique_ptr<StereoFrameSource>> make_camera_topic_source(const Participant& participant, int width_px,
                                                                    int height_px);
// Reads DIR/timestamps.txt at creation (errors name the file and line); images are read when due.
Result<std::unique_ptr<StereoFrameSource>> make_directory_source(const std::string& dir, int width_px, int height_px);
// Opens the V4L2 device (e.g. /dev/video0) for side-by-side frames of 2 * width_px x height_px,
// through `sys` (the kernel in flight; a test's emulated device elsewhere). A device that fails
// to open at start is an error; one lost later is reopened (see above).
Result<std::unique_ptr<StereoFrameSource>> make_v4l2_source(const std::string& device, int width_px, int height_px,
                                                            V4l2Syscalls& sys = kernel_v4l2_syscalls(),
                                                            double reopen_period_s = 1.0);

}  // namespace apace::rt

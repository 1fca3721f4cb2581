// The v4l2 stereo frame source: V4l2Capture frames split into the left and right images, and
// the camera reopened after it went away (see stereo_frame_source.hpp).
#include <algorithm>
#include <cmath>

#include "apace/rt/stereo_frame_source.hpp"
#include "apace/rt/v4l2_capture.hpp"

namespace apace::rt {

namespace {

class V4l2Source final : public StereoFrameSource {
 public:
  V4l2Source(V4l2Capture cap, V4l2Syscalls& sys, std::string device, int w, int h, std::uint64_t reopen_period_ns)
      : cap_(std::move(cap)), sys_(sys), device_(std::move(device)), w_(w), h_(h), reopen_period_ns_(reopen_period_ns) {}

  Result<bool> next(std::uint64_t now_ns, StereoFrame& out) override {
    if (!cap_.is_open() && !reopen(now_ns)) return false;
    const V4l2Dequeued d = cap_.dequeue();
    switch (d.kind) {
      case V4l2Dequeued::Kind::kFrame: break;
      case V4l2Dequeued::Kind::kNone: return false;
      case V4l2Dequeued::Kind::kCorrupt: ++corrupt_; return false;
      case V4l2Dequeued::Kind::kTransient: ++counters_.read_errors; return false;
      case V4l2Dequeued::Kind::kLost: lose(now_ns); return false;
    }
    split(d.data, out);
    out.stamp_ns = d.stamp_ns;
    if (!cap_.requeue(d.index)) lose(now_ns);
    return true;
  }
  std::uint64_t rejected() const noexcept override { return corrupt_; }
  bool device_lost() const noexcept override { return !cap_.is_open(); }
  DeviceCounters device_counters() const noexcept override { return counters_; }

 private:
  void lose(std::uint64_t now_ns) noexcept {
    cap_.close();
    ++counters_.device_losses;
    next_reopen_ns_ = now_ns + reopen_period_ns_;
  }
  bool reopen(std::uint64_t now_ns) {
    if (now_ns < next_reopen_ns_) return false;
    next_reopen_ns_ = now_ns + reopen_period_ns_;
    auto cap = V4l2Capture::open(sys_, device_, 2 * w_, h_);
    if (!cap) return false;  // still gone (or not yet enumerated): try again next period
    cap_ = std::move(*cap);
    ++counters_.reopens;
    return true;
  }
  // Fresh images each pair: the estimator keeps the previous ones.
  void split(const std::uint8_t* data, StereoFrame& out) const {
    out.left = cv::Mat(h_, w_, CV_8UC1);
    out.right = cv::Mat(h_, w_, CV_8UC1);
    const std::size_t stride = cap_.bytes_per_line();
    const bool yuyv = cap_.format() == V4l2Format::kYuyv;
    for (int y = 0; y < h_; ++y) {
      const std::uint8_t* row = data + stride * static_cast<std::size_t>(y);
      std::uint8_t* l = out.left.ptr<std::uint8_t>(y);
      std::uint8_t* r = out.right.ptr<std::uint8_t>(y);
      if (!yuyv) {
        std::copy(row, row + w_, l);
        std::copy(row + w_, row + 2 * w_, r);
        continue;
      }
      for (int x = 0; x < w_; ++x) l[x] = row[2 * x], r[x] = row[2 * (w_ + x)];  // Y of Y0 U Y1 V
    }
  }

  V4l2Capture cap_;
  V4l2Syscalls& sys_;
  std::string device_;
  int w_, h_;
  std::uint64_t reopen_period_ns_, next_reopen_ns_ = 0;
  std::uint64_t corrupt_ = 0;
  DeviceCounters counters_;
};

}  // namespace

Result<std::unique_ptr<StereoFrameSource>> make_v4l2_source(const std::string& device, int width_px, int height_px,
                                                            V4l2Syscalls& sys, double reopen_period_s) {
  if (!(reopen_period_s > 0 && reopen_period_s <= 3600))
    return make_error(ErrorCode::kInvalidArgument, "v4l2: reopen period must be in (0, 3600] s");
  auto cap = V4l2Capture::open(sys, device, 2 * width_px, height_px);
  if (!cap) return Unexpected<Error>{cap.error()};
  return std::unique_ptr<StereoFrameSource>(std::make_unique<V4l2Source>(
      std::move(*cap), sys, device, width_px, height_px, static_cast<std::uint64_t>(std::llround(reopen_period_s * 1e9))));
}

}  // namespace apace::rt

#pragma once
// Marks where the stereo VO calls into OpenCV, so that a caller can tell OpenCV's own heap
// allocations from the project's (the front end's allocation rule: project code allocates
// nothing after warm-up; OpenCV's allocations are counted and listed per call). A probe sees
// enter() and leave() around each call, on the thread that makes it; without a probe the
// marks cost one branch each.
#include <cstddef>
#include <cstdint>

namespace apace {

enum class LibraryCall : std::uint8_t {
  kBuildPyramid,       // cv::buildOpticalFlowPyramid, the frame's KLT pyramid
  kCornerEigenvalues,  // cv::cornerMinEigenVal, corner strengths for new points
  kDilate,             // cv::dilate, their non-maximum suppression
  kOpticalFlow,        // cv::calcOpticalFlowPyrLK, tracking and stereo matching
  kPnpRansac,          // cv::solvePnPRansac
  kPnpRefine,          // cv::solvePnPRefineLM
  kRodrigues,          // cv::Rodrigues, pose <-> rotation vector
  kProjectPoints,      // cv::projectPoints with its Jacobian, the PnP covariance
};
inline constexpr std::size_t kLibraryCallCount = 8;

constexpr const char* library_call_name(LibraryCall c) noexcept {
  switch (c) {
    case LibraryCall::kBuildPyramid: return "cv::buildOpticalFlowPyramid";
    case LibraryCall::kCornerEigenvalues: return "cv::cornerMinEigenVal";
    case LibraryCall::kDilate: return "cv::dilate";
    case LibraryCall::kOpticalFlow: return "cv::calcOpticalFlowPyrLK";
    case LibraryCall::kPnpRansac: return "cv::solvePnPRansac";
    case LibraryCall::kPnpRefine: return "cv::solvePnPRefineLM";
    case LibraryCall::kRodrigues: return "cv::Rodrigues";
    case LibraryCall::kProjectPoints: return "cv::projectPoints";
  }
  return "?";
}

class LibraryCallProbe {
 public:
  virtual void enter(LibraryCall call) noexcept = 0;
  virtual void leave(LibraryCall call) noexcept = 0;

 protected:
  ~LibraryCallProbe() = default;
};

// enter() now, leave() at the end of the scope (calls that throw leave too).
class ScopedLibraryCall {
 public:
  ScopedLibraryCall(LibraryCallProbe* probe, LibraryCall call) noexcept : probe_(probe), call_(call) {
    if (probe_) probe_->enter(call_);
  }
  ~ScopedLibraryCall() {
    if (probe_) probe_->leave(call_);
  }
  ScopedLibraryCall(const ScopedLibraryCall&) = delete;
  ScopedLibraryCall& operator=(const ScopedLibraryCall&) = delete;

 private:
  LibraryCallProbe* probe_;
  LibraryCall call_;
};

}  // namespace apace

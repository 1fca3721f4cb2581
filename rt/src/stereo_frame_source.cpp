// Stereo pair sources of apace-vio (see stereo_frame_source.hpp).
#include "apace/rt/stereo_frame_source.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "apace/rt/messages.hpp"

namespace apace::rt {

namespace {

class CameraTopicSource final : public StereoFrameSource {
 public:
  CameraTopicSource(Topic<msg::CameraFrames> topic, Reader<msg::CameraFrames> reader, int w, int h)
      : topic_(std::move(topic)), reader_(std::move(reader)), buffer_(std::make_unique<msg::CameraFrames>()), w_(w), h_(h) {}
  Result<bool> next(std::uint64_t, StereoFrame& out) override {
    auto r = take_latest_valid(reader_, *buffer_, rx_);
    if (!r) return make_error(ErrorCode::kIoError, "camera_topic: " + describe(r.error()));
    if (!*r) return false;
    if (static_cast<int>(buffer_->width_px) != w_ || static_cast<int>(buffer_->height_px) != h_ ||
        buffer_->header.stamp_ns == 0) {
      ++invalid_;
      return false;
    }
    // Into the caller's images (allocated at the first pair; the estimator keeps no reference
    // to them, only its own pyramids), not a fresh clone per pair.
    cv::Mat(h_, w_, CV_8UC1, buffer_->left).copyTo(out.left);
    cv::Mat(h_, w_, CV_8UC1, buffer_->right).copyTo(out.right);
    out.stamp_ns = buffer_->header.stamp_ns;
    return true;
  }
  std::uint64_t rejected() const noexcept override { return rx_.rejected() + invalid_; }
  const Reader<msg::CameraFrames>* camera_reader() const noexcept override { return &reader_; }

 private:
  Topic<msg::CameraFrames> topic_;
  Reader<msg::CameraFrames> reader_;
  std::unique_ptr<msg::CameraFrames> buffer_;  // 600 KiB: on the heap, allocated once
  ReceiveCounters rx_;
  std::uint64_t invalid_ = 0;
  int w_, h_;
};

class DirectorySource final : public StereoFrameSource {
 public:
  struct Entry {
    std::string name;
    double t_s;
  };
  DirectorySource(std::filesystem::path dir, std::vector<Entry> entries, int w, int h)
      : dir_(std::move(dir)), entries_(std::move(entries)), w_(w), h_(h) {}
  Result<bool> next(std::uint64_t now_ns, StereoFrame& out) override {
    if (finished()) return false;
    if (base_ns_ == 0) base_ns_ = now_ns;
    const Entry& e = entries_[index_];
    const auto due_ns = base_ns_ + static_cast<std::uint64_t>(std::llround((e.t_s - entries_.front().t_s) * 1e9));
    if (now_ns < due_ns) return false;
    for (auto [side, mat] : {std::pair{"left", &out.left}, std::pair{"right", &out.right}}) {
      const std::string path = (dir_ / side / (e.name + ".png")).string();
      std::error_code ec;
      if (!std::filesystem::is_regular_file(path, ec))  // checked here: OpenCV would log its own line
        return make_error(ErrorCode::kIoError, "directory: cannot read " + path + " (no such file)");
      *mat = cv::imread(path, cv::IMREAD_GRAYSCALE);
      if (mat->empty()) return make_error(ErrorCode::kIoError, "directory: cannot read " + path);
      if (mat->cols != w_ || mat->rows != h_)
        return make_error(ErrorCode::kInvalidArgument, "directory: " + path + " is " + std::to_string(mat->cols) + "x" +
                                                           std::to_string(mat->rows) + ", the calibration says " +
                                                           std::to_string(w_) + "x" + std::to_string(h_));
    }
    out.stamp_ns = due_ns;
    ++index_;
    return true;
  }
  bool finished() const noexcept override { return index_ >= entries_.size(); }

 private:
  std::filesystem::path dir_;
  std::vector<Entry> entries_;
  std::size_t index_ = 0;
  std::uint64_t base_ns_ = 0;
  int w_, h_;
};

}  // namespace

Result<std::unique_ptr<StereoFrameSource>> make_camera_topic_source(const Participant& participant, int width_px,
                                                                    int height_px) {
  if (width_px != static_cast<int>(msg::kImageWidthPx) || height_px != static_cast<int>(msg::kImageHeightPx))
    return make_error(ErrorCode::kInvalidArgument,
                      "camera_topic: CameraFrames_ carries " + std::to_string(msg::kImageWidthPx) + "x" +
                          std::to_string(msg::kImageHeightPx) + " pairs, the calibration says " +
                          std::to_string(width_px) + "x" + std::to_string(height_px));
  auto topic = Topic<msg::CameraFrames>::create(participant);
  if (!topic) return Unexpected<Error>{topic.error()};
  auto reader = Reader<msg::CameraFrames>::create(participant, *topic);
  if (!reader) return Unexpected<Error>{reader.error()};
  return std::unique_ptr<StereoFrameSource>(
      std::make_unique<CameraTopicSource>(std::move(*topic), std::move(*reader), width_px, height_px));
}

Result<std::unique_ptr<StereoFrameSource>> make_directory_source(const std::string& dir, int width_px, int height_px) {
  const std::filesystem::path root(dir);
  const std::string ts_path = (root / "timestamps.txt").string();
  std::ifstream f(ts_path);
  if (!f) return make_error(ErrorCode::kIoError, "directory: cannot open " + ts_path);
  std::vector<DirectorySource::Entry> entries;
  std::string line;
  for (int n = 1; std::getline(f, line); ++n) {
    if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    std::istringstream ss(line);
    std::string name, extra;
    double t = 0;
    if (!(ss >> name)) continue;  // blank or comment
    const auto where = ts_path + ":" + std::to_string(n) + ": ";
    if (!(ss >> t) || (ss >> extra) || !std::isfinite(t))
      return make_error(ErrorCode::kParseError, where + "expected \"NNNNNN T_S\"");
    if (name.size() != 6 || name.find_first_not_of("0123456789") != std::string::npos)
      return make_error(ErrorCode::kParseError, where + "frame name '" + name + "' is not six digits");
    if (!entries.empty() && !(t > entries.back().t_s))
      return make_error(ErrorCode::kParseError, where + "time must increase strictly");
    entries.push_back({name, t});
  }
  if (entries.empty()) return make_error(ErrorCode::kParseError, ts_path + ": no frames");
  for (const char* side : {"left", "right"})
    if (!std::filesystem::is_directory(root / side))
      return make_error(ErrorCode::kIoError, "directory: " + (root / side).string() + " is not a folder");
  return std::unique_ptr<StereoFrameSource>(std::make_unique<DirectorySource>(root, std::move(entries), width_px, height_px));
}

}  // namespace apace::rt

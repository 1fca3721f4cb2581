#include "apace/hil/record_node.hpp"

#include <sys/resource.h>

#include <optional>

#include "apace/rt/node_runner.hpp"

namespace apace::hil {

namespace {
constexpr std::string_view kName = "apace-record";
constexpr std::int64_t kPollPeriodNs = 50'000'000;  // the chunk flush period's check, without data

double cpu_seconds() noexcept {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& t : v) s += (s.empty() ? "" : ",") + t;
  return s;
}

class RecordNode final : public rt::Node {
 public:
  explicit RecordNode(const RecorderOptions& options) : options_(options) {}

  rt::StartStatus configure(rt::NodeContext& ctx) override {
    auto recorder = Recorder::create(ctx.participant(), options_);
    if (!recorder) return rt::cannot_start(recorder.error().message);
    recorder_.emplace(std::move(*recorder));
    ctx.set_period_ns(kPollPeriodNs);
    ctx.set_monotonic_only();
    rt::log_line(kName, "info", "recording " + joined(recorder_->topics()) + " to " + options_.out_path);
    return {};
  }

  Status bind(rt::ClockedLoop& loop) override {
    for (const dds_entity_t r : recorder_->readers())
      if (auto s = loop.wake_on(r); !s) return s;
    return {};
  }

  // Not a real-time step: serializing and writing allocate. Any failure ends the recording.
  rt::StepResult step(std::uint64_t) noexcept override {
    try {
      if (auto s = recorder_->poll(); !s) fail(s.error().message);
    } catch (const std::exception& e) {
      fail(e.what());
    }
    return failed_ ? rt::StepResult::kStop : rt::StepResult::kContinue;
  }

  int finish() override {
    if (!failed_)
      if (auto s = recorder_->poll(); !s) fail(s.error().message);
    if (auto s = recorder_->close(); !s && !failed_) fail(s.error().message);
    if (failed_) {
      rt::log_line(kName, "error", failure_);
      return 1;
    }
    const RecorderStats s = recorder_->stats();
    rt::log_line(kName, "info",
                 "cpu_s=" + std::to_string(cpu_seconds()) + " closed " + options_.out_path + ": " +
                     std::to_string(s.messages) + " messages, " + std::to_string(s.writer.chunks) + " chunks, " +
                     std::to_string(s.writer.file_bytes) + " bytes" +
                     (s.lost ? ", " + std::to_string(s.lost) + " samples lost in DDS" : ""));
    return 0;
  }

  void summarize(std::ostream& json) const override {
    const RecorderStats s = recorder_->stats();
    json << "\"messages\":" << s.messages << ",\"bytes\":" << s.bytes << ",\"lost\":" << s.lost
         << ",\"chunks\":" << s.writer.chunks << ",\"file_bytes\":" << s.writer.file_bytes;
  }

 private:
  void fail(std::string why) {
    failed_ = true;
    failure_ = std::move(why);
  }

  RecorderOptions options_;
  std::optional<Recorder> recorder_;
  bool failed_ = false;
  std::string failure_;
};
}  // namespace

int run_record(const rt::CommonOptions& options, const RecorderOptions& recorder) {
  return rt::run_node(kName, options, [&] { return std::make_unique<RecordNode>(recorder); });
}

}  // namespace apace::hil

#include "apace/hil/replayer.hpp"

#include <time.h>

#include <algorithm>
#include <map>
#include <thread>

#include "apace/hil/log_topics.hpp"
#include "apace/hil/mcap_reader.hpp"
#include "replayer_impl.hpp"
#include "apace/rt/messages.hpp"

namespace apace::hil {
namespace {
std::uint64_t mono_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000000ull + static_cast<std::uint64_t>(ts.tv_nsec);
}
}  // namespace

void move_stamps(const LogTopic& topic, void* sample, std::uint64_t replayed) noexcept {
  auto* header = static_cast<rt::msg::Header*>(sample);
  const auto delta = static_cast<std::int64_t>(replayed - header->stamp_ns);  // two's complement: signed
  header->stamp_ns = replayed;
  if (topic.topic != std::string_view(rt::MessageTraits<rt::msg::Imu>::kTopic)) return;
  auto& m = *static_cast<rt::msg::Imu*>(sample);
  for (std::uint32_t i = 0; i < std::min<std::uint32_t>(m.count, rt::msg::kMaxImuSamples); ++i) {
    const std::int64_t moved = static_cast<std::int64_t>(m.samples[i].stamp_ns) + delta;
    m.samples[i].stamp_ns = moved > 0 ? static_cast<std::uint64_t>(moved) : 1;
  }
}

std::uint64_t LogRestamp::replayed(std::uint64_t recorded, std::uint64_t due) noexcept {
  constexpr std::int64_t kMaxSkewNs = 1'000'000'000;
  if (!have_offset_) {
    have_offset_ = true;
    offset_ns_ = static_cast<std::int64_t>(due) - static_cast<std::int64_t>(recorded);
  }
  const std::int64_t mapped = static_cast<std::int64_t>(recorded) + offset_ns_;
  const std::int64_t skew = mapped - static_cast<std::int64_t>(due);
  return mapped > 0 && skew <= kMaxSkewNs && skew >= -kMaxSkewNs ? static_cast<std::uint64_t>(mapped) : due;
}

std::vector<std::string> default_replay_topics(const std::vector<std::string>& in_file) {
  std::vector<std::string> out;
  for (const auto& t : in_file)
    if (t == rt::MessageTraits<rt::msg::CameraFrames>::kTopic || t == rt::MessageTraits<rt::msg::Imu>::kTopic ||
        t.find("ground_truth") != std::string::npos)
      out.push_back(t);
  return out;
}

std::vector<std::string> default_lockstep_topics(const std::vector<std::string>& in_file,
                                                 const std::vector<std::string>& processes) {
  const bool with_vio = std::find(processes.begin(), processes.end(), "apace-vio") != processes.end();
  std::vector<std::string> out;
  for (const auto& t : in_file)
    if (t == rt::MessageTraits<rt::msg::CameraFrames>::kTopic || t == rt::MessageTraits<rt::msg::Goal>::kTopic ||
        (with_vio && t == rt::MessageTraits<rt::msg::Imu>::kTopic) ||
        (!with_vio && t == rt::MessageTraits<rt::msg::Odometry>::kTopic))
      out.push_back(t);
  return out;
}

Replayer::Replayer() = default;
Replayer::Replayer(Replayer&&) noexcept = default;
Replayer& Replayer::operator=(Replayer&&) noexcept = default;
Replayer::~Replayer() = default;

Result<Replayer> Replayer::create(const rt::Participant& participant, const ReplayOptions& options) {
  if (!(options.rate > 0.0) || options.rate > 1000.0)
    return make_error(ErrorCode::kInvalidArgument, "--rate must be in (0, 1000]");
  if (options.deterministic) {
    if (options.loop) return make_error(ErrorCode::kInvalidArgument, "--deterministic and --loop exclude each other");
    if (options.processes.empty()) return make_error(ErrorCode::kInvalidArgument, "--processes: empty list");
    for (const auto& p : options.processes)
      if (p.empty() || p.size() > 15) return make_error(ErrorCode::kInvalidArgument, "--processes: '" + p + "' is not a process name");
    if (!(options.step_s >= 1e-4 && options.step_s <= 1.0))
      return make_error(ErrorCode::kInvalidArgument, "--step-ms must be in [0.1, 1000]");
    rt::set_lockstep_qos(true);  // before the writers: the processes' lock-step QoS
  }
  auto reader = mcap::McapReader::open_file(options.path);
  if (!reader) return Unexpected<Error>{reader.error()};
  Replayer r;
  r.impl_ = std::make_unique<Impl>();
  auto& m = *r.impl_;
  m.options = options;
  m.reader = std::move(*reader);
  // Channels from the summary, or (a file without one) from a scan of its valid part.
  std::vector<mcap::Schema> schemas;
  std::vector<mcap::Channel> channels;
  if (auto summary = m.reader.read_summary()) {
    schemas = summary->schemas;
    channels = summary->channels;
  } else {
    return make_error(ErrorCode::kParseError, options.path + ": " + summary.error().message);
  }
  std::vector<std::string> in_file;
  for (const auto& c : channels) in_file.push_back(c.topic);
  std::vector<std::string> wanted = options.topics;
  if (wanted.empty()) wanted = options.deterministic ? default_lockstep_topics(in_file, options.processes)
                                                    : default_replay_topics(in_file);
  const bool all = wanted.size() == 1 && wanted[0] == "all";
  for (const auto& w : wanted)
    if (!all && std::find(in_file.begin(), in_file.end(), w) == in_file.end())
      return make_error(ErrorCode::kInvalidArgument, options.path + " has no topic " + w);
  for (const auto& c : channels) {
    if (!all && std::find(wanted.begin(), wanted.end(), c.topic) == wanted.end()) continue;
    if (options.deterministic && c.topic.rfind(rt::MessageTraits<rt::msg::Clock>::kTopic, 0) == 0) {
      if (all) continue;  // a recorded lock-step run's own clock: never replayed into a new one
      return make_error(ErrorCode::kInvalidArgument, c.topic + ": the conductor makes its own clock");
    }
    const LogTopic* t = find_log_topic(c.topic);
    const auto schema = std::find_if(schemas.begin(), schemas.end(), [&](const auto& s) { return s.id == c.schema_id; });
    if (!t || schema == schemas.end() || schema->name != t->schema_name() || c.message_encoding != "cdr") {
      if (all) continue;
      return make_error(ErrorCode::kInvalidArgument, c.topic + ": not an apace message topic with a CDR " +
                                                         (t ? t->schema_name() : std::string("apace_msgs")) + " schema");
    }
    Impl::Output o;
    o.topic = t;
    const dds_entity_t topic = dds_create_topic(participant.get(), t->descriptor, c.topic.c_str(), nullptr, nullptr);
    if (topic < 0) return make_error(ErrorCode::kIoError, "topic " + c.topic + ": " + dds_strretcode(topic));
    o.dds_topic = rt::Entity(topic);
    rt::QosHandle qos = rt::make_qos(t->qos);
    const dds_entity_t w = dds_create_writer(participant.get(), topic, qos.get(), nullptr);
    if (w < 0) return make_error(ErrorCode::kIoError, "writer " + c.topic + ": " + dds_strretcode(w));
    o.writer = rt::Entity(w);
    m.sample_size = std::max<std::size_t>(m.sample_size, t->sample_size());
    m.names.push_back(c.topic);
    m.outputs.emplace(c.id, std::move(o));
  }
  if (m.outputs.empty()) return make_error(ErrorCode::kInvalidArgument, options.path + ": no topic to replay");
  m.sample.reset(new std::max_align_t[(m.sample_size + sizeof(std::max_align_t) - 1) / sizeof(std::max_align_t)]);
  return r;
}

Status Replayer::run(const std::atomic<bool>& stop) {
  auto& m = *impl_;
  if (m.options.deterministic) return run_lockstep(m, stop);
  // Discovery: give every writer a chance to match before the first sample goes out.
  const std::uint64_t wait_end = mono_ns() + static_cast<std::uint64_t>(m.options.wait_for_readers_s * 1e9);
  while (mono_ns() < wait_end && !stop.load()) {
    bool all = true;
    for (const auto& [id, o] : m.outputs) {
      dds_publication_matched_status_t st{};
      if (dds_get_publication_matched_status(o.writer.get(), &st) != DDS_RETCODE_OK || st.current_count == 0) all = false;
    }
    if (all) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  Status failure;
  do {
    std::uint64_t first_log = 0, start_mono = 0;
    bool first = true;
    mcap::ScanCallbacks cb;
    cb.message = [&](const mcap::MessageView& msg) {
      if (stop.load(std::memory_order_relaxed)) return false;
      const auto it = m.outputs.find(msg.channel_id);
      if (it == m.outputs.end()) {
        ++m.stats.skipped;
        return true;
      }
      if (first) {
        first = false;
        first_log = msg.log_time_ns;
        start_mono = mono_ns();
      }
      if (!m.options.as_fast_as_possible) {
        const double offset_ns = static_cast<double>(msg.log_time_ns - std::min(msg.log_time_ns, first_log)) / m.options.rate;
        const std::uint64_t due = start_mono + static_cast<std::uint64_t>(offset_ns);
        // Sleep in slices so a stop request is seen within 50 ms.
        while (true) {
          const std::uint64_t now = mono_ns();
          if (now >= due) {
            m.stats.max_lateness_s = std::max(m.stats.max_lateness_s, static_cast<double>(now - due) * 1e-9);
            break;
          }
          if (stop.load(std::memory_order_relaxed)) return false;
          const std::uint64_t until = std::min<std::uint64_t>(due, now + 50'000'000ull);
          timespec ts{static_cast<time_t>(until / 1000000000ull), static_cast<long>(until % 1000000000ull)};
          clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
        }
      }
      const auto& out = it->second;
      void* sample = m.sample.get();
      if (auto st = deserialize_cdr(*out.topic, msg.data, msg.size, sample, m.scratch); !st) {
        failure = make_error(ErrorCode::kParseError, std::string(out.topic->topic) + " #" + std::to_string(msg.sequence) +
                                                         ": " + st.error().message);
        return false;
      }
      if (m.options.restamp) move_stamps(*out.topic, sample, mono_ns());
      if (const dds_return_t rc = dds_write(out.writer.get(), sample); rc != DDS_RETCODE_OK) {
        failure = make_error(ErrorCode::kIoError, "dds_write " + std::string(out.topic->topic) + ": " + dds_strretcode(rc));
        return false;
      }
      ++m.stats.published;
      return true;
    };
    if (auto st = m.reader.scan(cb); !st) return st;
    if (!failure) return failure;
    ++m.stats.loops;
  } while (m.options.loop && !stop.load());
  return {};
}

const ReplayStats& Replayer::stats() const { return impl_->stats; }
const std::vector<std::string>& Replayer::topics() const { return impl_->names; }

}  // namespace apace::hil

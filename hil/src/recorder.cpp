#include "apace/hil/recorder.hpp"

#include <time.h>

#include <algorithm>

#include "apace/hil/log_topics.hpp"

namespace apace::hil {
namespace {
std::uint64_t clock_ns(clockid_t c) {
  timespec ts{};
  clock_gettime(c, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000000ull + static_cast<std::uint64_t>(ts.tv_nsec);
}
constexpr int kBatch = 16;
}  // namespace

struct Recorder::Impl {
  struct Stream {
    const LogTopic* topic = nullptr;
    rt::Entity dds_topic, reader;
    std::uint16_t channel = 0;
    std::uint32_t sequence = 0;
  };
  std::vector<Stream> streams;
  std::vector<std::string> names;
  mcap::McapWriter writer;
  CdrWriter cdr;
  RecorderStats stats;
  RecorderOptions options;
  std::uint64_t last_flush_ns = 0;
  std::uint64_t unflushed = 0;

  Status take(Stream& s) {
    void* buf[kBatch] = {};
    dds_sample_info_t info[kBatch];
    while (true) {
      const dds_return_t n = dds_take(s.reader.get(), buf, info, kBatch, kBatch);
      if (n < 0) return make_error(ErrorCode::kIoError, "dds_take " + std::string(s.topic->topic) + ": " + dds_strretcode(n));
      if (n == 0) return {};
      const std::uint64_t now = clock_ns(CLOCK_REALTIME);
      Status st;
      for (int i = 0; i < n && st; ++i) {
        if (!info[i].valid_data) continue;
        const auto bytes = cdr.serialize(*s.topic, buf[i]);
        mcap::MessageView m;
        m.channel_id = s.channel;
        m.sequence = ++s.sequence;
        m.log_time_ns = now;
        m.publish_time_ns = info[i].source_timestamp > 0 ? static_cast<std::uint64_t>(info[i].source_timestamp) : now;
        m.data = bytes.data();
        m.size = bytes.size();
        st = writer.write(m);
        ++stats.messages;
        stats.bytes += bytes.size();
        ++unflushed;
      }
      dds_return_loan(s.reader.get(), buf, n);
      if (!st) return st;
      if (n < kBatch) return {};
    }
  }
  Status poll_all() {
    for (auto& s : streams)
      if (auto st = take(s); !st) return st;
    const std::uint64_t now = clock_ns(CLOCK_MONOTONIC);
    if (unflushed > 0 && now - last_flush_ns >= static_cast<std::uint64_t>(options.flush_period_s * 1e9)) {
      last_flush_ns = now;
      unflushed = 0;
      return writer.flush();
    }
    return {};
  }
};

Recorder::Recorder() = default;
Recorder::Recorder(Recorder&&) noexcept = default;
Recorder& Recorder::operator=(Recorder&&) noexcept = default;
Recorder::~Recorder() {
  if (impl_ && impl_->writer.is_open()) (void)impl_->writer.close();
}

Result<Recorder> Recorder::create(const rt::Participant& participant, const RecorderOptions& options) {
  Recorder r;
  r.impl_ = std::make_unique<Impl>();
  auto& m = *r.impl_;
  m.options = options;
  m.last_flush_ns = clock_ns(CLOCK_MONOTONIC);  // the first chunk waits flush_period_s like the others
  std::vector<const LogTopic*> wanted;
  if (options.topics.empty()) {
    for (const auto& t : log_topics()) wanted.push_back(&t);
  } else {
    for (const auto& name : options.topics) {
      const LogTopic* t = find_log_topic(name);
      if (!t) {
        std::string known;
        for (const auto& k : log_topics()) known += " " + std::string(k.topic);
        return make_error(ErrorCode::kInvalidArgument, "unknown topic '" + name + "' (known:" + known + ")");
      }
      if (std::find(wanted.begin(), wanted.end(), t) == wanted.end()) wanted.push_back(t);
    }
  }
  auto writer = mcap::McapWriter::open(options.out_path, options.writer);
  if (!writer) return Unexpected<Error>{writer.error()};
  m.writer = std::move(*writer);
  for (const LogTopic* t : wanted) {
    const std::string text(ros2_schema_text(*t));
    if (text.empty()) return make_error(ErrorCode::kNotConfigured, "no ros2msg schema generated for " + std::string(t->type));
    auto schema = m.writer.add_schema(t->schema_name(), "ros2msg", text);
    if (!schema) return Unexpected<Error>{schema.error()};
    auto channel = m.writer.add_channel(*schema, std::string(t->topic), "cdr",
                                        {{"dds_type", t->descriptor->m_typename},
                                         {"qos_profile", std::string(rt::qos_name(t->qos))}});
    if (!channel) return Unexpected<Error>{channel.error()};
    Impl::Stream s;
    s.topic = t;
    s.channel = *channel;
    const std::string name(t->topic);
    const dds_entity_t topic = dds_create_topic(participant.get(), t->descriptor, name.c_str(), nullptr, nullptr);
    if (topic < 0) return make_error(ErrorCode::kIoError, "topic " + name + ": " + dds_strretcode(topic));
    s.dds_topic = rt::Entity(topic);
    rt::QosHandle qos = rt::make_qos(t->qos);
    dds_qos_t* q = dds_create_qos();
    dds_copy_qos(q, qos.get());
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, options.history_depth);
    const dds_entity_t reader = dds_create_reader(participant.get(), topic, q, nullptr);
    dds_delete_qos(q);
    if (reader < 0) return make_error(ErrorCode::kIoError, "reader " + name + ": " + dds_strretcode(reader));
    s.reader = rt::Entity(reader);
    m.names.push_back(name);
    m.streams.push_back(std::move(s));
  }
  return r;
}

Status Recorder::poll() { return impl_->poll_all(); }

Status Recorder::close() {
  auto& m = *impl_;
  for (auto& s : m.streams) {
    dds_sample_lost_status_t lost{};
    if (dds_get_sample_lost_status(s.reader.get(), &lost) == DDS_RETCODE_OK) m.stats.lost += lost.total_count;
  }
  m.stats.writer = m.writer.stats();
  return m.writer.is_open() ? m.writer.close() : Status{};
}

RecorderStats Recorder::stats() const {
  RecorderStats s = impl_->stats;
  s.writer = impl_->writer.stats();
  return s;
}
const std::vector<std::string>& Recorder::topics() const { return impl_->names; }
std::vector<dds_entity_t> Recorder::readers() const {
  std::vector<dds_entity_t> r;
  for (const auto& s : impl_->streams) r.push_back(s.reader.get());
  return r;
}

}  // namespace apace::hil

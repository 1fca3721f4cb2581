#include "apace/hil/log_tools.hpp"

#include <algorithm>
#include <cinttypes>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <map>
#include <memory>

#include "apace/hil/log_topics.hpp"
#include "apace/hil/mcap_reader.hpp"
#include "apace/hil/mcap_writer.hpp"
#include "apace/rt/messages.hpp"

namespace apace::hil {
namespace {

std::string wall_time(std::uint64_t ns) {
  const std::time_t s = static_cast<std::time_t>(ns / 1000000000ull);
  std::tm tm{};
  gmtime_r(&s, &tm);
  char b[64];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%S", &tm);
  char f[80];
  std::snprintf(f, sizeof f, "%s.%03" PRIu64 "Z", b, static_cast<std::uint64_t>((ns / 1000000ull) % 1000));
  return f;
}
std::string fmt(const char* f, ...) __attribute__((format(printf, 1, 2)));
std::string fmt(const char* f, ...) {
  char b[512];
  va_list ap;
  va_start(ap, f);
  std::vsnprintf(b, sizeof b, f, ap);
  va_end(ap);
  return b;
}

// A sample buffer aligned for any generated struct.
struct SampleBuffer {
  std::unique_ptr<std::max_align_t[]> storage;
  std::size_t size = 0;
  void* get(std::size_t n) {
    if (n > size) {
      storage.reset(new std::max_align_t[(n + sizeof(std::max_align_t) - 1) / sizeof(std::max_align_t)]);
      size = n;
    }
    return storage.get();
  }
};

std::string header_text(const rt::msg::Header& h) {
  return fmt("v%u frame=%u seq=%" PRIu64 " stamp_ns=%" PRIu64, unsigned{h.version}, unsigned{h.frame}, h.seq, h.stamp_ns);
}

std::string c_name(const char* p, std::size_t n) { return std::string(p, strnlen(p, n)); }

// The fields a reader of `cat` wants to see first, per type.
std::string describe_sample(const LogTopic& t, const void* s) {
  using namespace rt::msg;
  const auto& h = *static_cast<const Header*>(s);  // every type starts with its header
  std::string out = header_text(h);
  if (t.type == "Odometry") {
    const auto& m = *static_cast<const Odometry*>(s);
    out += fmt(" position_m=[%.3f %.3f %.3f] orientation_xyzw=[%.4f %.4f %.4f %.4f] velocity_mps=[%.3f %.3f %.3f] state=%u source=%u",
               m.position_m[0], m.position_m[1], m.position_m[2], m.orientation_xyzw[0], m.orientation_xyzw[1],
               m.orientation_xyzw[2], m.orientation_xyzw[3], m.velocity_mps[0], m.velocity_mps[1], m.velocity_mps[2],
               unsigned{m.estimator_state}, unsigned{m.source});
  } else if (t.type == "Setpoint") {
    const auto& m = *static_cast<const Setpoint*>(s);
    out += fmt(" plan_id=%u mode=%u position_m=[%.3f %.3f %.3f] velocity_mps=[%.3f %.3f %.3f] yaw_rad=%.4f", m.plan_id,
               unsigned{m.mode}, m.position_m[0], m.position_m[1], m.position_m[2], m.velocity_mps[0], m.velocity_mps[1],
               m.velocity_mps[2], m.yaw_rad);
  } else if (t.type == "CameraFrames") {
    const auto& m = *static_cast<const CameraFrames*>(s);
    std::uint64_t sl = 0, sr = 0;
    for (std::size_t i = 0; i < sizeof m.left; ++i) sl += m.left[i];
    for (std::size_t i = 0; i < sizeof m.right; ++i) sr += m.right[i];
    out += fmt(" %ux%u exposure_ns=%" PRIu64 " mean_left=%.1f mean_right=%.1f", m.width_px, m.height_px, m.exposure_ns,
               static_cast<double>(sl) / sizeof m.left, static_cast<double>(sr) / sizeof m.right);
  } else if (t.type == "Goal") {
    const auto& m = *static_cast<const Goal*>(s);
    out += fmt(" goal_id=%u command=%u position_m=[%.3f %.3f %.3f]", m.goal_id, unsigned{m.command}, m.position_m[0],
               m.position_m[1], m.position_m[2]);
  } else if (t.type == "Trajectory") {
    const auto& m = *static_cast<const Trajectory*>(s);
    out += fmt(" plan_id=%u goal_id=%u start_time_ns=%" PRIu64 " knot_span_s=%.3f position_points=%u yaw_points=%u",
               m.plan_id, m.goal_id, m.start_time_ns, m.knot_span_s, m.num_position_points, m.num_yaw_points);
  } else if (t.type == "PlannerStatus") {
    const auto& m = *static_cast<const PlannerStatus*>(s);
    out += fmt(" plan_id=%u goal_id=%u last_status=%u planning_time_s=%.4f plans=%" PRIu64 " failures=%" PRIu64,
               m.plan_id, m.goal_id, unsigned{m.last_status}, m.planning_time_s, m.plans, m.failures);
  } else if (t.type == "Features") {
    const auto& m = *static_cast<const Features*>(s);
    out += fmt(" image_stamp_ns=%" PRIu64 " count=%u", m.image_stamp_ns, m.count);
  } else if (t.type == "LoopStatus") {
    const auto& m = *static_cast<const LoopStatus*>(s);
    out += " process=" + c_name(m.process, sizeof m.process) + " loop=" + c_name(m.loop, sizeof m.loop) +
           fmt(" iterations=%" PRIu64 " overruns=%" PRIu64 " max_work_ns=%" PRIu64, m.iterations, m.overruns, m.max_work_ns);
  }
  return out;
}

// Which apace type each channel of a scan carries (null: not a CDR apace_msgs channel).
struct ChannelTypes {
  std::map<std::uint16_t, std::string> schemas;
  std::map<std::uint16_t, std::pair<std::string, const LogTopic*>> channels;
  // `wanted` filters the channels whose type is kept (topic, type).
  template <class Wanted>
  void bind(mcap::ScanCallbacks& cb, Wanted wanted) {
    cb.schema = [this](const mcap::Schema& s) { schemas[s.id] = s.name; };
    cb.channel = [this, wanted](const mcap::Channel& c) {
      const LogTopic* t = c.message_encoding == "cdr" ? find_log_type(schemas[c.schema_id]) : nullptr;
      channels[c.id] = {c.topic, t && wanted(c.topic, *t) ? t : nullptr};
    };
  }
};

Status with_path(const std::string& path, Status st) {
  if (st) return st;
  return make_error(st.error().code, path + ": " + st.error().message);
}

struct ChannelInfo {
  std::string topic, schema, encoding;
  std::uint64_t count = 0, first = 0, last = 0;
};

}  // namespace

Status log_info(const std::string& path, std::ostream& out) {
  auto reader = mcap::McapReader::open_file(path);
  if (!reader) return Unexpected<Error>{reader.error()};
  std::map<std::uint16_t, ChannelInfo> channels;
  std::map<std::uint16_t, std::string> schemas;
  std::uint64_t messages = 0, chunks = 0, start = 0, end = 0;
  std::string source;
  auto summary = reader->read_summary();
  if (summary) {
    source = "summary";
    for (const auto& s : summary->schemas) schemas[s.id] = s.name;
    for (const auto& c : summary->channels) channels[c.id] = {c.topic, schemas[c.schema_id], c.message_encoding};
    if (!summary->statistics) return make_error(ErrorCode::kParseError, path + ": the summary has no Statistics record");
    const auto& st = *summary->statistics;
    messages = st.message_count;
    chunks = st.chunk_count;
    start = st.message_start_time;
    end = st.message_end_time;
    for (const auto& [id, n] : st.channel_message_counts) channels[id].count = n;
    // Per-channel time ranges from the chunk indexes (a chunk's range bounds its channels').
    for (const auto& ci : summary->chunk_indexes)
      for (const auto& [id, off] : ci.message_index_offsets) {
        (void)off;
        auto& c = channels[id];
        c.first = c.first == 0 ? ci.message_start_time : std::min(c.first, ci.message_start_time);
        c.last = std::max(c.last, ci.message_end_time);
      }
  } else {
    source = "linear scan (" + summary.error().message + ")";
    mcap::ScanCallbacks cb;
    cb.schema = [&](const mcap::Schema& s) { schemas[s.id] = s.name; };
    cb.channel = [&](const mcap::Channel& c) { channels[c.id] = {c.topic, schemas[c.schema_id], c.message_encoding}; };
    cb.message = [&](const mcap::MessageView& m) {
      auto& c = channels[m.channel_id];
      if (c.count++ == 0) c.first = m.log_time_ns;
      c.last = std::max(c.last, m.log_time_ns);
      if (messages++ == 0) start = m.log_time_ns;
      start = std::min(start, m.log_time_ns);
      end = std::max(end, m.log_time_ns);
      return true;
    };
    mcap::ScanProgress progress;
    const auto st = reader->scan(cb, &progress);
    chunks = progress.chunks;
    if (!st) source += "; the scan stopped: " + st.error().message;
  }
  const double duration_s = messages > 0 ? static_cast<double>(end - start) * 1e-9 : 0.0;
  out << "file:      " << path << " (" << reader->size() << " bytes)\n"
      << "profile:   " << reader->header().profile << ", library " << reader->header().library << "\n"
      << "read from: " << source << "\n"
      << "messages:  " << messages << " in " << chunks << " chunks\n";
  if (messages > 0)
    out << "start:     " << wall_time(start) << " (" << start << " ns)\n"
        << "end:       " << wall_time(end) << " (" << end << " ns)\n"
        << fmt("duration:  %.3f s\n", duration_s);
  out << "topics:\n";
  for (const auto& [id, c] : channels) {
    const double span = c.count > 1 ? static_cast<double>(c.last - c.first) * 1e-9 : 0.0;
    const double rate = span > 0 ? static_cast<double>(c.count - 1) / span : 0.0;
    out << fmt("  %-32s %-32s %8" PRIu64 " msgs  %8.2f Hz  (%s)\n", c.topic.c_str(), c.schema.c_str(), c.count, rate,
               c.encoding.c_str());
  }
  return {};
}

Status log_cat(const std::string& path, const std::string& topic, std::uint64_t limit, std::ostream& out) {
  auto reader = mcap::McapReader::open_file(path);
  if (!reader) return Unexpected<Error>{reader.error()};
  std::vector<std::uint8_t> scratch;
  SampleBuffer sample;
  std::uint64_t printed = 0;
  ChannelTypes types;
  mcap::ScanCallbacks cb;
  types.bind(cb, [](const std::string&, const LogTopic&) { return true; });
  cb.message = [&](const mcap::MessageView& m) {
    const auto& [name, type] = types.channels[m.channel_id];
    if (!topic.empty() && name != topic) return true;
    out << m.log_time_ns << " " << name << " #" << m.sequence << " ";
    if (!type) {
      out << m.size << " bytes (schema " << "not in the apace message set)\n";
    } else if (auto st = deserialize_cdr(*type, m.data, m.size, sample.get(type->sample_size()), scratch); !st) {
      out << "undecodable: " << st.error().message << "\n";
    } else {
      out << describe_sample(*type, sample.get(type->sample_size())) << "\n";
    }
    return limit == 0 || ++printed < limit;
  };
  return with_path(path, reader->scan(cb));
}

Status log_export_csv(const std::string& path, const std::string& topic, std::ostream& out) {
  auto reader = mcap::McapReader::open_file(path);
  if (!reader) return Unexpected<Error>{reader.error()};
  std::vector<std::uint8_t> scratch;
  SampleBuffer sample;
  std::string kind;  // Odometry or Setpoint: one table per file
  Status failure;
  ChannelTypes types;
  mcap::ScanCallbacks cb;
  types.bind(cb, [topic](const std::string& name, const LogTopic& t) {
    return topic.empty() ? t.type == "Odometry" : name == topic;
  });
  cb.message = [&](const mcap::MessageView& m) {
    const auto& [name, type] = types.channels[m.channel_id];
    if (!type) return true;
    if (type->type != "Odometry" && type->type != "Setpoint") {
      failure = make_error(ErrorCode::kInvalidArgument,
                           name + " carries " + std::string(type->type) + ": export-csv takes Odometry or Setpoint topics");
      return false;
    }
    if (kind.empty()) {
      kind = type->type;
      out << (kind == "Odometry"
                  ? "topic,log_time_ns,publish_time_ns,stamp_ns,seq,x_m,y_m,z_m,qx,qy,qz,qw,vx_mps,vy_mps,vz_mps,estimator_state\n"
                  : "topic,log_time_ns,publish_time_ns,stamp_ns,seq,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,yaw_rad,mode\n");
    } else if (kind != type->type) {
      failure = make_error(ErrorCode::kInvalidArgument, "export-csv: Odometry and Setpoint topics in one table: name one --topic");
      return false;
    }
    void* s = sample.get(type->sample_size());
    if (auto st = deserialize_cdr(*type, m.data, m.size, s, scratch); !st) {
      failure = make_error(ErrorCode::kParseError, name + " #" + std::to_string(m.sequence) + ": " + st.error().message);
      return false;
    }
    const auto& h = *static_cast<const rt::msg::Header*>(s);
    out << name << "," << m.log_time_ns << "," << m.publish_time_ns << "," << h.stamp_ns << "," << h.seq;
    if (kind == "Odometry") {
      const auto& o = *static_cast<const rt::msg::Odometry*>(s);
      out << fmt(",%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%u\n", o.position_m[0], o.position_m[1],
                 o.position_m[2], o.orientation_xyzw[0], o.orientation_xyzw[1], o.orientation_xyzw[2],
                 o.orientation_xyzw[3], o.velocity_mps[0], o.velocity_mps[1], o.velocity_mps[2],
                 unsigned{o.estimator_state});
    } else {
      const auto& p = *static_cast<const rt::msg::Setpoint*>(s);
      out << fmt(",%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%u\n", p.position_m[0], p.position_m[1], p.position_m[2],
                 p.velocity_mps[0], p.velocity_mps[1], p.velocity_mps[2], p.yaw_rad, unsigned{p.mode});
    }
    return true;
  };
  auto st = with_path(path, reader->scan(cb));
  if (!failure) return failure;
  if (!st) return st;
  if (kind.empty())
    return make_error(ErrorCode::kInvalidArgument,
                      topic.empty() ? "no Odometry topic in the file (name one with --topic)" : "no messages on " + topic);
  return {};
}

Result<RecoverReport> log_recover(const std::string& in, const std::string& out, mcap::Compression compression) {
  if (in == out) return make_error(ErrorCode::kInvalidArgument, "recover: the output must be a new file");
  auto reader = mcap::McapReader::open_file(in);
  if (!reader) return Unexpected<Error>{reader.error()};
  mcap::WriterOptions wo;
  wo.compression = compression;
  wo.profile = reader->header().profile;
  auto writer = mcap::McapWriter::open(out, wo);
  if (!writer) return Unexpected<Error>{writer.error()};
  std::map<std::uint16_t, std::uint16_t> schema_ids, channel_ids;
  Status write_error;
  mcap::ScanCallbacks cb;
  cb.schema = [&](const mcap::Schema& s) {
    if (write_error && !schema_ids.count(s.id)) {
      auto id = writer->add_schema(s.name, s.encoding, s.data);
      if (!id) write_error = Unexpected<Error>{id.error()};
      else schema_ids[s.id] = *id;
    }
  };
  cb.channel = [&](const mcap::Channel& c) {
    if (write_error && !channel_ids.count(c.id)) {
      auto id = writer->add_channel(c.schema_id ? schema_ids[c.schema_id] : 0, c.topic, c.message_encoding, c.metadata);
      if (!id) write_error = Unexpected<Error>{id.error()};
      else channel_ids[c.id] = *id;
    }
  };
  RecoverReport report;
  cb.message = [&](const mcap::MessageView& m) {
    if (write_error) {
      mcap::MessageView copy = m;
      copy.channel_id = channel_ids[m.channel_id];
      write_error = writer->write(copy);
      ++report.messages;
    }
    return static_cast<bool>(write_error);
  };
  mcap::ScanProgress progress;
  const auto st = reader->scan(cb, &progress);
  if (!write_error) return Unexpected<Error>{write_error.error()};
  if (auto c = writer->close(); !c) return Unexpected<Error>{c.error()};
  report.chunks = progress.chunks;
  report.valid_bytes = progress.valid_end;
  report.input_bytes = reader->size();
  report.input_was_complete = st.has_value() && progress.footer;
  if (!st) report.stopped_at = st.error().message;
  return report;
}

}  // namespace apace::hil

// The lock-step conductor (apace-replay --deterministic). Simulated time starts at
// rt::kClockStartNs and advances by step_s; a message logged at log time L is due at
// kClockStartNs + (L - first log time) and re-sequenced per topic; its stamps move by the one
// offset of the whole log (LogRestamp: capture times kept, and an image's IMU samples beside
// it), or to the due time when they are on another clock.
// Before step k (time T_k) every message due at or before T_k is published; then each
// process, in the given order, gets a Clock_ {step, T_k, required_seq} and is waited for
// (its ClockAck_); required_seq holds, per gated topic, the last seq published so far by the
// replay or reported in an ack. A process runs its bodies only once it has seen those
// samples, so no input ordering depends on DDS timing: the outputs are a function of the log.
#include <time.h>

#include <algorithm>
#include <cstring>

#include "apace/rt/clocked_loop.hpp"
#include "apace/rt/messages.hpp"
#include "replayer_impl.hpp"

namespace apace::hil {
namespace {

std::uint64_t wall_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000000ull + static_cast<std::uint64_t>(ts.tv_nsec);
}

// The Clock_ topic index of a replayed topic (-1: not gated).
int clock_index(std::string_view topic) {
  using rt::MessageTraits;
  namespace m = rt::msg;
  if (topic == MessageTraits<m::CameraFrames>::kTopic) return static_cast<int>(m::ClockTopic::kCameraFrames);
  if (topic == MessageTraits<m::Odometry>::kTopic) return static_cast<int>(m::ClockTopic::kOdometry);
  if (topic == MessageTraits<m::Goal>::kTopic) return static_cast<int>(m::ClockTopic::kGoal);
  if (topic == MessageTraits<m::Trajectory>::kTopic) return static_cast<int>(m::ClockTopic::kTrajectory);
  if (topic == MessageTraits<m::Setpoint>::kTopic) return static_cast<int>(m::ClockTopic::kSetpoint);
  if (topic == MessageTraits<m::AutopilotStatus>::kTopic) return static_cast<int>(m::ClockTopic::kAutopilotStatus);
  if (topic == MessageTraits<m::Imu>::kTopic) return static_cast<int>(m::ClockTopic::kImu);
  return -1;
}

const char* topic_of(int clock_index) {
  using rt::MessageTraits;
  namespace m = rt::msg;
  switch (static_cast<m::ClockTopic>(clock_index)) {
    case m::ClockTopic::kCameraFrames: return MessageTraits<m::CameraFrames>::kTopic;
    case m::ClockTopic::kOdometry: return MessageTraits<m::Odometry>::kTopic;
    case m::ClockTopic::kGoal: return MessageTraits<m::Goal>::kTopic;
    case m::ClockTopic::kTrajectory: return MessageTraits<m::Trajectory>::kTopic;
    case m::ClockTopic::kSetpoint: return MessageTraits<m::Setpoint>::kTopic;
    case m::ClockTopic::kAutopilotStatus: return MessageTraits<m::AutopilotStatus>::kTopic;
    case m::ClockTopic::kImu: return MessageTraits<m::Imu>::kTopic;
  }
  return "?";
}

class Conductor {
 public:
  Conductor(Replayer::Impl& m, const std::atomic<bool>& stop) : m_(m), stop_(stop) {}

  Status run() {
    if (auto s = open(); !s) return s;
    if (auto s = handshake(); !s) return s;
    const std::uint64_t step_ns = static_cast<std::uint64_t>(m_.options.step_s * 1e9);
    std::uint64_t first_log = 0, last_due = rt::kClockStartNs;
    bool first = true;
    Status failure;
    std::map<std::uint16_t, std::uint64_t> channel_seq;
    LogRestamp restamp;
    const std::uint64_t wall_start = wall_ns();
    mcap::ScanCallbacks cb;
    cb.message = [&](const mcap::MessageView& msg) {
      if (stop_.load(std::memory_order_relaxed)) return false;
      const auto it = m_.outputs.find(msg.channel_id);
      if (it == m_.outputs.end()) {
        ++m_.stats.skipped;
        return true;
      }
      if (first) {
        first = false;
        first_log = msg.log_time_ns;
      }
      const std::uint64_t due = rt::kClockStartNs + (msg.log_time_ns - std::min(msg.log_time_ns, first_log));
      last_due = std::max(last_due, due);
      while (now_ns(step_ns) < due) {  // the steps before this message is due
        if (auto s = step(now_ns(step_ns)); !s) {
          failure = s;
          return false;
        }
      }
      const auto& out = it->second;
      void* sample = m_.sample.get();
      if (auto st = deserialize_cdr(*out.topic, msg.data, msg.size, sample, m_.scratch); !st) {
        failure = make_error(ErrorCode::kParseError, std::string(out.topic->topic) + " #" +
                                                         std::to_string(msg.sequence) + ": " + st.error().message);
        return false;
      }
      auto* header = static_cast<rt::msg::Header*>(sample);
      move_stamps(*out.topic, sample, restamp.replayed(header->stamp_ns, due));
      header->seq = ++channel_seq[msg.channel_id];
      if (const dds_return_t rc = dds_write(out.writer.get(), sample); rc != DDS_RETCODE_OK) {
        failure = make_error(ErrorCode::kIoError, "dds_write " + std::string(out.topic->topic) + ": " + dds_strretcode(rc));
        return false;
      }
      if (const int i = clock_index(out.topic->topic); i >= 0) {
        required_[i] = header->seq;
        replayed_[i] = true;
      }
      ++m_.stats.published;
      return true;
    };
    if (auto st = m_.reader.scan(cb); !st) return st;
    if (!failure) return failure;
    const std::uint64_t end = last_due + static_cast<std::uint64_t>(m_.options.tail_s * 1e9);
    while (now_ns(step_ns) <= end && !stop_.load(std::memory_order_relaxed))
      if (auto s = step(now_ns(step_ns)); !s) return s;
    m_.stats.wall_s = static_cast<double>(wall_ns() - wall_start) * 1e-9;
    m_.stats.simulated_s = static_cast<double>(step_ * step_ns) * 1e-9;
    m_.stats.steps = step_;
    for (std::uint32_t i = 0; i < rt::msg::kClockTopics; ++i) m_.stats.last_seq[i] = required_[i];
    finish();
    return {};
  }

 private:
  std::uint64_t now_ns(std::uint64_t step_ns) const { return rt::kClockStartNs + step_ * step_ns; }

  Status open() {
    // The participant of the replay writers (any of them names it).
    const dds_entity_t pp = dds_get_participant(m_.outputs.begin()->second.writer.get());
    if (pp < 0) return make_error(ErrorCode::kIoError, std::string("dds_get_participant: ") + dds_strretcode(pp));
    const auto* ct = rt::MessageTraits<rt::msg::Clock>::descriptor();
    const auto* at = rt::MessageTraits<rt::msg::ClockAck>::descriptor();
    const dds_entity_t clock_topic = dds_create_topic(pp, ct, rt::MessageTraits<rt::msg::Clock>::kTopic, nullptr, nullptr);
    const dds_entity_t ack_topic = dds_create_topic(pp, at, rt::MessageTraits<rt::msg::ClockAck>::kTopic, nullptr, nullptr);
    if (clock_topic < 0 || ack_topic < 0) return make_error(ErrorCode::kIoError, "lockstep: cannot create the clock topics");
    clock_topic_ = rt::Entity(clock_topic);
    ack_topic_ = rt::Entity(ack_topic);
    rt::QosHandle qos = rt::make_qos(rt::QosProfile::kClock);
    const dds_entity_t w = dds_create_writer(pp, clock_topic, qos.get(), nullptr);
    const dds_entity_t r = dds_create_reader(pp, ack_topic, qos.get(), nullptr);
    if (w < 0 || r < 0) return make_error(ErrorCode::kIoError, "lockstep: cannot create the clock writer / ack reader");
    clock_writer_ = rt::Entity(w);
    ack_reader_ = rt::Entity(r);
    const dds_entity_t ws = dds_create_waitset(pp);
    if (ws < 0) return make_error(ErrorCode::kIoError, "lockstep: cannot create a waitset");
    waitset_ = rt::Entity(ws);
    const dds_entity_t cond = dds_create_readcondition(r, DDS_NOT_READ_SAMPLE_STATE | DDS_ANY_VIEW_STATE | DDS_ANY_INSTANCE_STATE);
    if (cond < 0 || dds_waitset_attach(ws, cond, cond) != DDS_RETCODE_OK)
      return make_error(ErrorCode::kIoError, "lockstep: cannot wait on the ack reader");
    return {};
  }

  // Every process has matched the clock and ack topics, and every replay writer a reader.
  Status handshake() {
    const std::size_t n = m_.options.processes.size();
    const std::uint64_t end = wall_ns() + static_cast<std::uint64_t>(m_.options.step_timeout_s * 1e9);
    const std::uint64_t readers_end = wall_ns() + static_cast<std::uint64_t>(m_.options.wait_for_readers_s * 1e9);
    while (true) {
      dds_publication_matched_status_t pub{};
      dds_subscription_matched_status_t sub{};
      dds_get_publication_matched_status(clock_writer_.get(), &pub);
      dds_get_subscription_matched_status(ack_reader_.get(), &sub);
      bool outputs = true;
      for (const auto& [id, o] : m_.outputs) {
        dds_publication_matched_status_t st{};
        if (dds_get_publication_matched_status(o.writer.get(), &st) != DDS_RETCODE_OK || st.current_count == 0) outputs = false;
      }
      const bool processes = pub.current_count >= n && sub.current_count >= n;
      if (processes && (outputs || wall_ns() >= readers_end)) return {};
      if (stop_.load()) return make_error(ErrorCode::kIoError, "lockstep: stopped before the first step");
      if (wall_ns() >= end)
        return make_error(ErrorCode::kIoError,
                          "lockstep: " + std::to_string(std::min<std::uint32_t>(sub.current_count, pub.current_count)) +
                              " of " + std::to_string(n) + " processes (" + joined_processes() +
                              ") on rt/apace/clock after " + std::to_string(m_.options.step_timeout_s) +
                              " s: start them with clock.source: lockstep in the same domain");
      timespec ts{0, 10'000'000};
      nanosleep(&ts, nullptr);
    }
  }

  // A process whose next body is due after `now` is not stepped (it would run nothing).
  Status step(std::uint64_t now) {
    ++step_;
    next_due_.resize(m_.options.processes.size(), 0);
    for (std::size_t i = 0; i < m_.options.processes.size(); ++i) {
      if (now < next_due_[i]) continue;
      if (auto s = send(m_.options.processes[i], now, rt::msg::ClockCommand::kStep); !s) return s;
      if (auto s = wait_ack(m_.options.processes[i], &next_due_[i]); !s) return s;
    }
    return {};
  }

  Status send(const std::string& process, std::uint64_t now, rt::msg::ClockCommand command) {
    rt::msg::Clock c{};
    rt::stamp(c.header, rt::msg::kFrameMapEnu, ++clock_seq_, now);
    c.step = step_;
    c.now_ns = now;
    std::memcpy(c.process, process.data(), std::min(process.size(), sizeof c.process - 1));
    c.command = static_cast<std::uint8_t>(command);
    for (std::uint32_t i = 0; i < rt::msg::kClockTopics; ++i) c.required_seq[i] = required_[i];
    if (const dds_return_t rc = dds_write(clock_writer_.get(), &c); rc != DDS_RETCODE_OK)
      return make_error(ErrorCode::kIoError, std::string("lockstep: dds_write clock: ") + dds_strretcode(rc));
    return {};
  }

  Status wait_ack(const std::string& process, std::uint64_t* next_due) {
    const std::uint64_t end = wall_ns() + static_cast<std::uint64_t>(m_.options.step_timeout_s * 1e9);
    while (true) {
      void* buf[1] = {nullptr};
      dds_sample_info_t info[1];
      const dds_return_t n = dds_take(ack_reader_.get(), buf, info, 1, 1);
      if (n < 0) return make_error(ErrorCode::kIoError, std::string("lockstep: dds_take ack: ") + dds_strretcode(n));
      if (n == 1) {
        bool mine = false;
        if (info[0].valid_data) {
          const auto* a = static_cast<const rt::msg::ClockAck*>(buf[0]);
          const std::string_view name(a->process, strnlen(a->process, sizeof a->process));
          if (a->header.version == rt::msg::kVersion && name == process && a->step == step_) {
            mine = true;
            *next_due = a->next_due_ns;
            for (std::uint32_t i = 0; i < rt::msg::kClockTopics; ++i) {
              if (a->published_seq[i] != 0 && replayed_[i]) clash_ = static_cast<int>(i);
              required_[i] = std::max<std::uint64_t>(required_[i], a->published_seq[i]);
            }
          }
        }
        dds_return_loan(ack_reader_.get(), buf, n);
        if (clash_ >= 0)  // two writers' sequence numbers on one topic: the gates would mean nothing
          return make_error(ErrorCode::kInvalidArgument,
                            "lockstep: " + process + " writes " + topic_of(clash_) +
                                ", which the log replays too: leave it out of --topics");
        if (mine) return {};
        continue;
      }
      if (stop_.load()) return make_error(ErrorCode::kIoError, "lockstep: stopped");
      const std::uint64_t now = wall_ns();
      if (now >= end)
        return make_error(ErrorCode::kIoError, "lockstep: no answer from " + process + " to step " +
                                                   std::to_string(step_) + " within " +
                                                   std::to_string(m_.options.step_timeout_s) + " s (it exited or hangs)");
      dds_waitset_wait(waitset_.get(), nullptr, 0, static_cast<dds_duration_t>(std::min<std::uint64_t>(end - now, 50'000'000)));
    }
  }

  // The end command: the processes exit 0.
  void finish() {
    ++step_;
    for (const auto& p : m_.options.processes) (void)send(p, 0, rt::msg::ClockCommand::kEnd);
    --step_;
    // Reliable delivery of the end command before the participant goes away.
    dds_wait_for_acks(clock_writer_.get(), DDS_SECS(2));
  }

  std::string joined_processes() const {
    std::string s;
    for (const auto& p : m_.options.processes) s += (s.empty() ? "" : ",") + p;
    return s;
  }

  Replayer::Impl& m_;
  const std::atomic<bool>& stop_;
  rt::Entity clock_topic_, ack_topic_, clock_writer_, ack_reader_, waitset_;
  std::uint64_t required_[rt::msg::kClockTopics] = {};
  bool replayed_[rt::msg::kClockTopics] = {};
  int clash_ = -1;
  std::uint64_t step_ = 0, clock_seq_ = 0;
  std::vector<std::uint64_t> next_due_;  // per process, from its last ack
};

}  // namespace

Status run_lockstep(Replayer::Impl& m, const std::atomic<bool>& stop) {
  Conductor c(m, stop);
  return c.run();
}

}  // namespace apace::hil

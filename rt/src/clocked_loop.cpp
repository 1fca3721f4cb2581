#include "apace/rt/clocked_loop.hpp"

#include <algorithm>
#include <cstring>

#include "apace/rt/process_common.hpp"

namespace apace::rt {

namespace {
constexpr std::uint32_t kNotRead = DDS_NOT_READ_SAMPLE_STATE | DDS_ANY_VIEW_STATE | DDS_ANY_INSTANCE_STATE;
constexpr int kPeek = 64;  // clock samples taken per look (bounded loop)

const char* topic_name(msg::ClockTopic t) {
  switch (t) {
    case msg::ClockTopic::kCameraFrames: return MessageTraits<msg::CameraFrames>::kTopic;
    case msg::ClockTopic::kOdometry: return MessageTraits<msg::Odometry>::kTopic;
    case msg::ClockTopic::kGoal: return MessageTraits<msg::Goal>::kTopic;
    case msg::ClockTopic::kTrajectory: return MessageTraits<msg::Trajectory>::kTopic;
    case msg::ClockTopic::kSetpoint: return MessageTraits<msg::Setpoint>::kTopic;
    case msg::ClockTopic::kAutopilotStatus: return MessageTraits<msg::AutopilotStatus>::kTopic;
    case msg::ClockTopic::kImu: return MessageTraits<msg::Imu>::kTopic;
  }
  return "?";
}

Status attach(dds_entity_t waitset, dds_entity_t reader) {
  const dds_entity_t cond = dds_create_readcondition(reader, kNotRead);
  if (cond < 0) return make_error(ErrorCode::kIoError, describe(DdsError{cond, dds_strretcode(cond), "dds_create_readcondition"}));
  if (const dds_return_t rc = dds_waitset_attach(waitset, cond, cond); rc != DDS_RETCODE_OK)
    return make_error(ErrorCode::kIoError, describe(DdsError{rc, dds_strretcode(rc), "dds_waitset_attach"}));
  return {};
}
}  // namespace

Result<ClockedLoop> ClockedLoop::create(const Participant& participant, std::string_view process,
                                        std::int64_t period_ns, const ClockSettings& clock,
                                        const std::atomic<bool>& interrupt) {
  if (period_ns <= 0) return make_error(ErrorCode::kInvalidArgument, "loop period must be positive");
  ClockedLoop loop(period_ns);
  loop.interrupt_ = &interrupt;
  loop.process_ = std::string(process.substr(0, sizeof(msg::Clock{}.process) - 1));
  if (clock.source != "lockstep") return loop;
  loop.lockstep_ = true;
  loop.timeout_ns_ = static_cast<std::int64_t>(clock.timeout_s * 1e9);
  auto ct = Topic<msg::Clock>::create(participant);
  auto at = Topic<msg::ClockAck>::create(participant);
  if (!ct) return Unexpected<Error>{ct.error()};
  if (!at) return Unexpected<Error>{at.error()};
  auto cr = Reader<msg::Clock>::create(participant, *ct);
  auto aw = Writer<msg::ClockAck>::create(participant, *at);
  if (!cr) return Unexpected<Error>{cr.error()};
  if (!aw) return Unexpected<Error>{aw.error()};
  const dds_entity_t ws = dds_create_waitset(participant.get());
  if (ws < 0) return make_error(ErrorCode::kIoError, describe(DdsError{ws, dds_strretcode(ws), "dds_create_waitset"}));
  loop.waitset_ = Entity(ws);
  if (auto s = attach(ws, cr->get()); !s) return Unexpected<Error>{s.error()};
  const dds_entity_t gs = dds_create_waitset(participant.get());
  if (gs < 0) return make_error(ErrorCode::kIoError, describe(DdsError{gs, dds_strretcode(gs), "dds_create_waitset"}));
  loop.gate_waitset_ = Entity(gs);
  loop.clock_topic_ = std::move(*ct);
  loop.ack_topic_ = std::move(*at);
  loop.clock_reader_ = std::move(*cr);
  loop.ack_writer_ = std::move(*aw);
  std::memcpy(loop.ack_.process, loop.process_.data(), loop.process_.size());
  return loop;
}

ClockedLoop::~ClockedLoop() = default;

Status ClockedLoop::add_gate(msg::ClockTopic topic, dds_entity_t reader, Peek peek) {
  if (static_cast<std::uint32_t>(topic) >= msg::kClockTopics)
    return make_error(ErrorCode::kInvalidArgument, "clock topic index out of range");
  if (auto s = attach(gate_waitset_.get(), reader); !s) return s;
  gates_.push_back({topic, reader, 0, std::move(peek)});
  return {};
}

Status ClockedLoop::add_wake(dds_entity_t reader) {
  if (!wake_waitset_.valid()) {
    const dds_entity_t ws = dds_create_waitset(dds_get_participant(reader));
    if (ws < 0) return make_error(ErrorCode::kIoError, describe(DdsError{ws, dds_strretcode(ws), "dds_create_waitset"}));
    wake_waitset_ = Entity(ws);
  }
  return attach(wake_waitset_.get(), reader);
}

void ClockedLoop::wait_input(std::uint64_t deadline_ns) noexcept {
  const std::uint64_t now = monotonic_ns();
  if (now >= deadline_ns) return;
  // A relative timeout: DDS's absolute times are on the wall clock, the loop's on CLOCK_MONOTONIC.
  if (dds_waitset_wait(wake_waitset_.get(), nullptr, 0, static_cast<dds_duration_t>(deadline_ns - now)) < 0)
    (void)sleep_until_ns(deadline_ns);  // never spin on a broken waitset
}

void ClockedLoop::report_output(msg::ClockTopic topic, std::function<std::uint64_t()> last_seq) {
  if (lockstep_) outputs_.emplace_back(topic, std::move(last_seq));
}

std::uint64_t ClockedLoop::stop_time_ns(double duration_s) noexcept {
  if (!lockstep_) return rt::stop_time_ns(duration_s);
  wall_end_ns_ = rt::stop_time_ns(duration_s);
  return 0;
}

void ClockedLoop::record_work(std::uint64_t ns) noexcept {
  stats_.work.record(static_cast<std::int64_t>(ns));
  stats_.lateness.record(0);
  ++stats_.iterations;
}

// Takes Clock_ samples until one for this process with a new step is found (kept in clock_).
bool ClockedLoop::take_clock() noexcept {
  for (int i = 0; i < kPeek; ++i) {
    bool mine = false;
    auto r = clock_reader_->take_visit([&](const msg::Clock& c) {
      if (c.header.version != msg::kVersion || c.step <= last_step_) return;
      const std::size_t n = strnlen(c.process, sizeof c.process);
      if (std::string_view(c.process, n) != process_) return;
      clock_ = c;
      mine = true;
    });
    if (!r) {
      failure_ = std::string("lockstep: ") + r.error().what + ": " + r.error().text;
      return false;
    }
    if (mine) return true;
    if (*r == 0) return false;
  }
  return false;
}

bool ClockedLoop::wait_step() noexcept {
  const std::uint64_t start = monotonic_ns();
  if (wall_end_ns_ != 0 && start >= wall_end_ns_) return false;  // --duration (wall time)
  const std::uint64_t deadline = start + static_cast<std::uint64_t>(timeout_ns_);
  auto expired = [&](const char* what) {
    failure_ = std::string("lockstep: ") + what + " for " + std::to_string(static_cast<double>(timeout_ns_) * 1e-9) +
               " s (clock.timeout_s): the conductor (apace-replay --deterministic) stopped or an input was lost";
    return false;
  };
  auto wait_slice = [&](dds_entity_t waitset) -> bool {  // false: stop (signal, duration)
    if (interrupt_->load(std::memory_order_relaxed)) return false;
    const std::uint64_t now = monotonic_ns();
    if (wall_end_ns_ != 0 && now >= wall_end_ns_) return false;
    const std::uint64_t left = deadline > now ? deadline - now : 0;
    dds_waitset_wait(waitset, nullptr, 0, static_cast<dds_duration_t>(std::min<std::uint64_t>(left, 50'000'000)));
    return true;
  };
  // 1. The next Clock_ addressed to this process.
  while (!take_clock()) {
    if (!failure_.empty()) return false;
    if (monotonic_ns() >= deadline) return expired(started_ ? "no clock step" : "no first clock step");
    if (!wait_slice(waitset_.get())) return false;
  }
  if (clock_.command == static_cast<std::uint8_t>(msg::ClockCommand::kEnd)) return false;
  // 2. Every gated input up to the required sequence number (all previous steps' outputs).
  // Every gate is peeked each time, so no unread sample keeps the waitset triggered.
  while (true) {
    const Gate* missing = nullptr;
    for (Gate& g : gates_) {
      const std::uint64_t need = clock_.required_seq[static_cast<std::size_t>(g.topic)];
      if (const dds_return_t n = g.peek(g.reader, g.seen); n < 0) {
        failure_ = std::string("lockstep: dds_read: ") + dds_strretcode(n);
        return false;
      }
      if (g.seen < need) missing = &g;
    }
    if (!missing) break;
    if (monotonic_ns() >= deadline) {
      const std::string what = std::string("waiting for ") + topic_name(missing->topic) + " seq " +
                               std::to_string(clock_.required_seq[static_cast<std::size_t>(missing->topic)]) +
                               " (have " + std::to_string(missing->seen) + ") at step " + std::to_string(clock_.step);
      return expired(what.c_str());
    }
    if (!wait_slice(gate_waitset_.get())) return false;
  }
  last_step_ = clock_.step;
  step_now_ns_ = clock_.now_ns;
  if (!started_) {
    started_ = true;
    next_due_ns_ = clock_.now_ns;  // the first body runs at the first step's time
  }
  ++steps_;
  return true;
}

void ClockedLoop::ack(std::uint64_t iterations) noexcept {
  stamp(ack_.header, msg::kFrameMapEnu, ++ack_.header.seq, step_now_ns_);
  ack_.step = clock_.step;
  ack_.iterations = iterations;
  ack_.next_due_ns = next_due_ns_;
  for (const auto& [topic, last] : outputs_) ack_.published_seq[static_cast<std::size_t>(topic)] = last();
  if (auto w = ack_writer_->write(ack_); !w) failure_ = std::string("lockstep: ") + w.error().what + ": " + w.error().text;
}

}  // namespace apace::rt

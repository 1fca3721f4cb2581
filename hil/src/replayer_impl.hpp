#pragma once
// Replayer's state, shared by the timed replay (replayer.cpp) and the lock-step conductor
// (lockstep_conductor.cpp).
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "apace/hil/log_topics.hpp"
#include "apace/hil/mcap_reader.hpp"
#include "apace/hil/replayer.hpp"
#include "apace/rt/messages.hpp"

namespace apace::hil {

struct Replayer::Impl {
  struct Output {
    const LogTopic* topic = nullptr;
    rt::Entity dds_topic, writer;
  };
  ReplayOptions options;
  mcap::McapReader reader;
  std::map<std::uint16_t, Output> outputs;  // by channel id; channels not replayed are absent
  std::vector<std::string> names;
  ReplayStats stats;
  std::vector<std::uint8_t> scratch;
  std::unique_ptr<std::max_align_t[]> sample;
  std::size_t sample_size = 0;
};

// The stamps of a replayed sample: its header stamp moved to `replayed`, and an Imu_ batch's
// sample stamps by as much.
void move_stamps(const LogTopic& topic, void* sample, std::uint64_t replayed) noexcept;

// The lock-step replay's stamps: every recorded stamp moves by one offset (the first
// message's recorded stamp to its due time), so capture times keep their spacing and their
// order across topics (an image stamped at capture, its IMU samples beside it); a stamp that
// offset would put more than 1 s from the message's due time (another clock: a synthetic log)
// becomes the due time.
class LogRestamp {
 public:
  std::uint64_t replayed(std::uint64_t recorded, std::uint64_t due) noexcept;

 private:
  bool have_offset_ = false;
  std::int64_t offset_ns_ = 0;
};

// apace-replay --deterministic: the messages on the simulated clock, the processes stepped in
// lock-step (lockstep_conductor.cpp).
Status run_lockstep(Replayer::Impl& m, const std::atomic<bool>& stop);

}  // namespace apace::hil

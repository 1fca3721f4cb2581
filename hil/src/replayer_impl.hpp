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

// A replayed Imu_ batch whose header stamp moved from `recorded` to `replayed`: its samples
// move by as much (their spacing kept).
void shift_imu_samples(rt::msg::Imu& m, std::uint64_t recorded, std::uint64_t replayed) noexcept;

// apace-replay --deterministic: the messages on the simulated clock, the processes stepped in
// lock-step (lockstep_conductor.cpp).
Status run_lockstep(Replayer::Impl& m, const std::atomic<bool>& stop);

}  // namespace apace::hil

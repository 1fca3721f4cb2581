#pragma once
// MCAP -> DDS: publishes a log's sensor topics with their recorded timing (log_time
// differences scaled by 1/rate) or as fast as possible, optionally in a loop. Real-time
// replay re-stamps Header_.stamp_ns to the replay clock (CLOCK_MONOTONIC at publication)
// so the receivers' staleness checks see fresh data.
// Deterministic replay (--deterministic) conducts a lock-step run instead: simulated time in
// fixed steps, each message re-stamped (and re-sequenced per topic) to it, and the processes
// (clock.source: lockstep) stepped one after the other on rt/apace/clock (clocked_loop.hpp):
// as fast as they compute, and bit-identical for the same log and build.
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "apace/core/error.hpp"
#include "apace/rt/dds.hpp"

namespace apace::hil {

// Topics replayed by default: the sensor side of a flight (camera frames, the IMU) and any ground
// truth topic (names containing "ground_truth"), which scoring uses.
std::vector<std::string> default_replay_topics(const std::vector<std::string>& topics_in_file);

// Deterministic replay's default: camera frames, the goal, and the odometry unless apace-vio
// is one of the stepped processes (it makes the odometry then, and gets the IMU).
std::vector<std::string> default_lockstep_topics(const std::vector<std::string>& topics_in_file,
                                                 const std::vector<std::string>& processes);

struct ReplayOptions {
  std::string path;
  std::vector<std::string> topics;  // empty: default_replay_topics; {"all"}: every known topic in the file
  double rate = 1.0;
  bool as_fast_as_possible = false;
  bool loop = false;
  bool restamp = true;
  double wait_for_readers_s = 2.0;  // before the first message: until every writer has a reader
  // Deterministic (lock-step) replay.
  bool deterministic = false;
  std::vector<std::string> processes = {"apace-planner", "apace-setpoint"};  // stepped in this order
  double step_s = 0.01;             // simulated time per step
  double tail_s = 0.5;              // simulated time stepped after the last message
  double step_timeout_s = 30.0;     // no ack (or no process) this long: error
};

struct ReplayStats {
  std::uint64_t published = 0;
  std::uint64_t skipped = 0;   // on topics not replayed
  std::uint64_t loops = 0;
  double max_lateness_s = 0.0;  // behind the scaled original timing
  // Deterministic replay.
  std::uint64_t steps = 0;
  double simulated_s = 0.0;     // simulated time stepped
  double wall_s = 0.0;          // wall time of the stepping
  std::uint64_t last_seq[8] = {};  // per rt::msg::ClockTopic: the last seq published (replayed or acked)
};

class Replayer {
 public:
  static Result<Replayer> create(const rt::Participant& participant, const ReplayOptions& options);
  Replayer();
  Replayer(Replayer&&) noexcept;
  Replayer& operator=(Replayer&&) noexcept;
  ~Replayer();
  Status run(const std::atomic<bool>& stop);
  const ReplayStats& stats() const;
  const std::vector<std::string>& topics() const;

  struct Impl;  // src/replayer_impl.hpp (the timed replay and the lock-step conductor share it)

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace apace::hil

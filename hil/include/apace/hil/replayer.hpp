#pragma once
// MCAP -> DDS: publishes a log's sensor topics with their recorded timing (log_time
// differences scaled by 1/rate) or as fast as possible, optionally in a loop. Real-time
// replay re-stamps Header_.stamp_ns to the replay clock (CLOCK_MONOTONIC at publication)
// so the receivers' staleness checks see fresh data.
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "apace/core/error.hpp"
#include "apace/rt/dds.hpp"

namespace apace::hil {

// Topics replayed by default: the sensor side of a flight (camera frames) and any ground
// truth topic (names containing "ground_truth"), which scoring uses.
std::vector<std::string> default_replay_topics(const std::vector<std::string>& topics_in_file);

struct ReplayOptions {
  std::string path;
  std::vector<std::string> topics;  // empty: default_replay_topics; {"all"}: every known topic in the file
  double rate = 1.0;
  bool as_fast_as_possible = false;
  bool loop = false;
  bool restamp = true;
  double wait_for_readers_s = 2.0;  // before the first message: until every writer has a reader
};

struct ReplayStats {
  std::uint64_t published = 0;
  std::uint64_t skipped = 0;   // on topics not replayed
  std::uint64_t loops = 0;
  double max_lateness_s = 0.0;  // behind the scaled original timing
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

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace apace::hil

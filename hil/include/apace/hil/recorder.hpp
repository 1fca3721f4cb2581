#pragma once
// DDS -> MCAP: subscribes to the log topics (QoS of their profile, a deeper history so a
// burst is queued rather than overwritten), and writes every valid sample as CDR with its
// receive time (log_time, CLOCK_REALTIME) and DDS source timestamp (publish_time). Not
// real-time: serializing, compressing and writing allocate (rt/README.md).
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "apace/core/error.hpp"
#include "apace/hil/mcap_writer.hpp"
#include "apace/rt/dds.hpp"

namespace apace::hil {

struct RecorderOptions {
  std::string out_path;
  std::vector<std::string> topics;  // empty: every log topic
  mcap::WriterOptions writer;
  double flush_period_s = 0.5;      // a chunk older than this is written even if not full
  std::int32_t history_depth = 8;
};

struct RecorderStats {
  std::uint64_t messages = 0;
  std::uint64_t bytes = 0;           // CDR bytes recorded
  std::uint64_t lost = 0;            // samples DDS reports lost (sample_lost status)
  mcap::WriterStats writer;
};

class Recorder {
 public:
  static Result<Recorder> create(const rt::Participant& participant, const RecorderOptions& options);
  Recorder();
  Recorder(Recorder&&) noexcept;
  Recorder& operator=(Recorder&&) noexcept;
  ~Recorder();
  // Takes what is waiting on every reader once (no wait), and writes a chunk that waited
  // flush_period_s; apace-record's node calls it when a reader has data (readers()).
  Status poll();
  Status close();
  RecorderStats stats() const;
  const std::vector<std::string>& topics() const;
  std::vector<dds_entity_t> readers() const;  // one per topic, to wait on

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace apace::hil

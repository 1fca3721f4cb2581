#pragma once
// The apace-log commands as library functions: info, cat, export-csv, recover.
#include <cstdint>
#include <ostream>
#include <string>

#include "apace/core/error.hpp"
#include "apace/hil/mcap_records.hpp"

namespace apace::hil {

// Topics (type, count, rate), message count, time range. Uses the summary; a file without
// one (cut off) is counted by a linear scan, and the output says so.
Status log_info(const std::string& path, std::ostream& out);

// One line per message: log time, topic, sequence, then the decoded header and main fields.
// topic empty: all. limit 0: no limit.
Status log_cat(const std::string& path, const std::string& topic, std::uint64_t limit, std::ostream& out);

// CSV of every pose-carrying message (Odometry: pose and velocity; Setpoint: position,
// velocity, yaw) on `topic` (empty: every Odometry topic). Header line first.
Status log_export_csv(const std::string& path, const std::string& topic, std::ostream& out);

struct RecoverReport {
  std::uint64_t messages = 0;
  std::uint64_t chunks = 0;
  std::uint64_t valid_bytes = 0;   // of the input that were complete records
  std::uint64_t input_bytes = 0;
  bool input_was_complete = false;  // the input already had a valid end
  std::string stopped_at;           // the error that ended the valid part (empty if none)
};
// Copies every complete chunk's schemas, channels and messages of `in` (a file cut off by a
// crash, or a corrupted one: the copy stops at the first bad record) into a new, complete
// file `out` with a summary.
Result<RecoverReport> log_recover(const std::string& in, const std::string& out, mcap::Compression compression);

}  // namespace apace::hil

#pragma once
// Fixed-bucket latency histogram (no allocation): bucket 0 holds [0, 1 us), bucket i >= 1
// holds [2^(i-1), 2^i) us, and the last bucket everything from 2^(N-2) us up (N = 24: the last
// bucket starts at 2^22 us ~ 4.2 s). Percentiles are reported as the upper edge of the bucket
// that holds them (a bound, never an underestimate), except that max is exact.
#include <array>
#include <cstdint>
#include <string>

namespace apace::rt {

class LatencyHistogram {
 public:
  static constexpr int kBuckets = 24;

  void record(std::int64_t ns) noexcept;
  void reset() noexcept { *this = LatencyHistogram{}; }

  std::uint64_t count() const noexcept { return count_; }
  std::int64_t max_ns() const noexcept { return max_ns_; }
  std::int64_t min_ns() const noexcept { return count_ ? min_ns_ : 0; }
  double mean_ns() const noexcept { return count_ ? static_cast<double>(sum_ns_) / static_cast<double>(count_) : 0.0; }
  const std::array<std::uint64_t, kBuckets>& buckets() const noexcept { return buckets_; }
  // Upper edge (ns) of the bucket holding quantile q in [0, 1]; max_ns() for the last bucket.
  std::int64_t quantile_upper_ns(double q) const noexcept;

  static int bucket_of(std::int64_t ns) noexcept;
  static std::int64_t bucket_lower_ns(int i) noexcept;
  static std::int64_t bucket_upper_ns(int i) noexcept;  // exclusive; INT64_MAX for the last

  // One JSON object: count, mean/min/max, p50/p90/p99/p999 upper bounds, buckets (start-up
  // or shutdown only: allocates).
  std::string to_json() const;

 private:
  std::array<std::uint64_t, kBuckets> buckets_{};
  std::uint64_t count_ = 0;
  std::int64_t sum_ns_ = 0;
  std::int64_t max_ns_ = 0;
  std::int64_t min_ns_ = 0;
};

}  // namespace apace::rt

#include "apace/rt/histogram.hpp"

#include <algorithm>
#include <bit>
#include <limits>
#include <sstream>

namespace apace::rt {

int LatencyHistogram::bucket_of(std::int64_t ns) noexcept {
  if (ns < 1000) return 0;
  const auto us = static_cast<std::uint64_t>(ns / 1000);  // >= 1
  const int b = static_cast<int>(std::bit_width(us));                    // us in [2^(b-1), 2^b)
  return std::min(b, kBuckets - 1);
}

std::int64_t LatencyHistogram::bucket_lower_ns(int i) noexcept {
  if (i <= 0) return 0;
  return (std::int64_t{1} << (i - 1)) * 1000;
}

std::int64_t LatencyHistogram::bucket_upper_ns(int i) noexcept {
  if (i >= kBuckets - 1) return std::numeric_limits<std::int64_t>::max();
  return (std::int64_t{1} << i) * 1000;
}

void LatencyHistogram::record(std::int64_t ns) noexcept {
  if (ns < 0) ns = 0;  // a wake-up before the deadline counts as on time
  ++buckets_[static_cast<std::size_t>(bucket_of(ns))];
  if (count_ == 0 || ns < min_ns_) min_ns_ = ns;
  if (ns > max_ns_) max_ns_ = ns;
  ++count_;
  sum_ns_ += ns;
}

std::int64_t LatencyHistogram::quantile_upper_ns(double q) const noexcept {
  if (count_ == 0) return 0;
  q = std::clamp(q, 0.0, 1.0);
  const auto rank = static_cast<std::uint64_t>(q * static_cast<double>(count_ - 1)) + 1;
  std::uint64_t seen = 0;
  for (int i = 0; i < kBuckets; ++i) {
    seen += buckets_[static_cast<std::size_t>(i)];
    if (seen >= rank) return std::min(bucket_upper_ns(i), max_ns_);
  }
  return max_ns_;
}

std::string LatencyHistogram::to_json() const {
  std::ostringstream o;
  o << "{\"count\":" << count_ << ",\"mean_ns\":" << static_cast<std::int64_t>(mean_ns()) << ",\"min_ns\":" << min_ns()
    << ",\"max_ns\":" << max_ns_ << ",\"p50_upper_ns\":" << quantile_upper_ns(0.5)
    << ",\"p90_upper_ns\":" << quantile_upper_ns(0.9) << ",\"p99_upper_ns\":" << quantile_upper_ns(0.99)
    << ",\"p999_upper_ns\":" << quantile_upper_ns(0.999) << ",\"bucket_upper_us\":[";
  for (int i = 0; i < kBuckets; ++i) {
    if (i) o << ',';
    if (i == kBuckets - 1)
      o << "null";
    else
      o << bucket_upper_ns(i) / 1000;
  }
  o << "],\"buckets\":[";
  for (int i = 0; i < kBuckets; ++i) o << (i ? "," : "") << buckets_[static_cast<std::size_t>(i)];
  o << "]}";
  return o.str();
}

}  // namespace apace::rt

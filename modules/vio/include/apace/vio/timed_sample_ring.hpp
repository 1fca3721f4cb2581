#pragma once
// A fixed-capacity ring of time-stamped samples (sized at construction, no allocation
// afterwards), shared by the gyro integrator and the IMU buffer, with the coverage rule both
// use: an interval [t0, t1] is covered when samples reach both ends within max_gap_s and no
// two consecutive samples inside it are further apart than that.
#include <algorithm>
#include <cstddef>
#include <vector>

namespace apace {

// Sample: any type with a `double t_s` member.
template <class Sample>
class TimedSampleRing {
 public:
  explicit TimedSampleRing(std::size_t capacity) : ring_(std::max<std::size_t>(capacity, 2)) {}

  // False (and nothing changes) when the sample's time is not after the last one's. A full
  // ring drops its oldest sample.
  bool push(const Sample& s) noexcept {
    if (size_ > 0 && !(s.t_s > at(size_ - 1).t_s)) return false;
    if (size_ == ring_.size()) head_ = (head_ + 1) % ring_.size(), --size_;
    ring_[(head_ + size_) % ring_.size()] = s;
    ++size_;
    return true;
  }

  // The i-th oldest sample, i < size().
  const Sample& at(std::size_t i) const noexcept { return ring_[(head_ + i) % ring_.size()]; }
  std::size_t size() const noexcept { return size_; }
  void clear() noexcept { size_ = 0; }

  // t1 == t0 is covered when its neighbourhood is.
  bool covers(double t0_s, double t1_s, double max_gap_s) const noexcept {
    if (size_ < 2 || !(t1_s >= t0_s)) return false;
    if (at(0).t_s > t0_s + max_gap_s || at(size_ - 1).t_s < t1_s - max_gap_s) return false;
    for (std::size_t i = 0; i + 1 < size_; ++i) {
      const double a = at(i).t_s, b = at(i + 1).t_s;
      if (b - a > max_gap_s && b > t0_s && a < t1_s) return false;
    }
    return true;
  }

  // Forgets the samples no interval starting at t_s or later needs: all before the last one
  // at or before t_s.
  void discard_before(double t_s) noexcept {
    while (size_ >= 2 && at(1).t_s <= t_s) head_ = (head_ + 1) % ring_.size(), --size_;
  }

 private:
  std::vector<Sample> ring_;
  std::size_t head_ = 0, size_ = 0;
};

}  // namespace apace

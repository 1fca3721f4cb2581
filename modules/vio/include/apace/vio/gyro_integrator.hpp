#pragma once
// The body's rotation between two times from gyroscope samples, for the VO's prediction: a
// fixed-capacity buffer (sized at construction, no allocation afterwards) of rate samples,
// integrated with the midpoint rule and the rate interpolated linearly at the interval's ends.
// An interval is covered when samples reach both ends, with no gap between consecutive
// samples (or between an end and its nearest sample) above max_gap_s; otherwise there is no
// answer and the caller keeps its constant-rate prediction. The rates are taken as measured:
// the gyroscope's bias is not estimated (a consumer MEMS turn-on bias of ~0.3 deg/s costs
// ~0.15 deg over a half-second loss).
#include <Eigen/Core>
#include <cstddef>
#include <optional>

#include "apace/core/error.hpp"
#include "apace/vio/timed_sample_ring.hpp"

namespace apace {

struct GyroSample {
  double t_s = 0.0;
  Eigen::Vector3d rate_body_radps = Eigen::Vector3d::Zero();
};

class GyroIntegrator {
 public:
  explicit GyroIntegrator(std::size_t capacity = 1024, double max_gap_s = 0.05);

  // Errors: non-finite values, time not after the previous sample's. A full buffer drops its
  // oldest sample.
  Status add(double t_s, const Eigen::Vector3d& rate_body_radps);
  // R_body(t0)^T R_body(t1), or nothing when the samples do not cover [t0, t1].
  std::optional<Eigen::Matrix3d> rotation(double t0_s, double t1_s) const;
  // Forgets the samples no later interval starting at t_s needs (those before the last one
  // at or before t_s).
  void discard_before(double t_s) noexcept { ring_.discard_before(t_s); }
  void clear() noexcept { ring_.clear(); }
  std::size_t size() const noexcept { return ring_.size(); }

 private:
  Eigen::Vector3d rate_at(std::size_t i, double t_s) const noexcept;  // between samples i and i+1

  TimedSampleRing<GyroSample> ring_;
  double max_gap_s_;
};

}  // namespace apace

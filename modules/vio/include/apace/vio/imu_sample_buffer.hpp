#pragma once
// The IMU samples (specific force and rate, body frame) between the VO's keyframes, and their
// preintegration over one keyframe interval for the back end (imu_factor.hpp): a
// fixed-capacity ring (sized at construction, no allocation afterwards). An interval is
// covered under the rule of gyro_integrator.hpp: samples reach both ends within max_gap_s and
// no two consecutive samples inside it are further apart; beyond the first or last sample the
// nearest one holds, inside the samples are interpolated linearly at the interval's ends.
#include <Eigen/Core>
#include <cstddef>
#include <optional>

#include "apace/core/error.hpp"
#include "apace/vio/imu_preintegration.hpp"
#include "apace/vio/timed_sample_ring.hpp"

namespace apace {

struct ImuBufferSample {
  double t_s = 0.0;
  Eigen::Vector3d accel_body_mps2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_body_radps = Eigen::Vector3d::Zero();
};

class ImuSampleBuffer {
 public:
  explicit ImuSampleBuffer(std::size_t capacity = 4096, double max_gap_s = 0.05);

  // Errors: non-finite values, time not after the previous sample's. A full buffer drops its
  // oldest sample.
  Status add(double t_s, const Eigen::Vector3d& accel_body_mps2, const Eigen::Vector3d& gyro_body_radps);
  // [t0, t1] preintegrated at the linearization bias, or nothing when the samples do not
  // cover it (or t1 <= t0).
  std::optional<ImuPreintegration> preintegrate(double t0_s, double t1_s, const ImuPreintegrationNoise& noise,
                                                const ImuBias& bias) const;
  // Forgets the samples no interval starting at t_s or later needs.
  void discard_before(double t_s) noexcept { ring_.discard_before(t_s); }
  void clear() noexcept { ring_.clear(); }
  std::size_t size() const noexcept { return ring_.size(); }

 private:
  ImuBufferSample sample_at(double t_s) const noexcept;

  TimedSampleRing<ImuBufferSample> ring_;
  double max_gap_s_;
};

}  // namespace apace

// IMU samples between keyframes (see imu_sample_buffer.hpp).
#include "apace/vio/imu_sample_buffer.hpp"

#include <algorithm>
#include <cmath>

namespace apace {

ImuSampleBuffer::ImuSampleBuffer(std::size_t capacity, double max_gap_s) : ring_(capacity), max_gap_s_(max_gap_s) {}

Status ImuSampleBuffer::add(double t_s, const Eigen::Vector3d& accel_body_mps2, const Eigen::Vector3d& gyro_body_radps) {
  if (!std::isfinite(t_s) || !accel_body_mps2.allFinite() || !gyro_body_radps.allFinite())
    return make_error(ErrorCode::kInvalidArgument, "imu: non-finite sample");
  if (!ring_.push(ImuBufferSample{t_s, accel_body_mps2, gyro_body_radps}))
    return make_error(ErrorCode::kInvalidArgument, "imu: sample time not after the previous one");
  return {};
}

ImuBufferSample ImuSampleBuffer::sample_at(double t_s) const noexcept {
  const ImuBufferSample& first = ring_.at(0);
  if (t_s <= first.t_s) return ImuBufferSample{t_s, first.accel_body_mps2, first.gyro_body_radps};
  for (std::size_t i = 0; i + 1 < ring_.size(); ++i) {
    const ImuBufferSample &a = ring_.at(i), &b = ring_.at(i + 1);
    if (b.t_s < t_s) continue;
    const double u = (t_s - a.t_s) / (b.t_s - a.t_s);
    return ImuBufferSample{t_s, (1.0 - u) * a.accel_body_mps2 + u * b.accel_body_mps2,
                           (1.0 - u) * a.gyro_body_radps + u * b.gyro_body_radps};
  }
  const ImuBufferSample& last = ring_.at(ring_.size() - 1);
  return ImuBufferSample{t_s, last.accel_body_mps2, last.gyro_body_radps};
}

std::optional<ImuPreintegration> ImuSampleBuffer::preintegrate(double t0_s, double t1_s, const ImuPreintegrationNoise& noise,
                                                               const ImuBias& bias) const {
  if (!(t1_s > t0_s) || !ring_.covers(t0_s, t1_s, max_gap_s_)) return std::nullopt;
  auto pre = ImuPreintegration::create(noise, bias);
  if (!pre) return std::nullopt;
  const auto feed = [&](const ImuBufferSample& s) { return static_cast<bool>(pre->integrate(s.t_s, s.accel_body_mps2, s.gyro_body_radps)); };
  if (!feed(sample_at(t0_s))) return std::nullopt;
  for (std::size_t i = 0; i < ring_.size(); ++i) {
    const ImuBufferSample& s = ring_.at(i);
    if (s.t_s > t0_s && s.t_s < t1_s && !feed(s)) return std::nullopt;
  }
  if (!feed(sample_at(t1_s))) return std::nullopt;
  return std::move(*pre);
}

}  // namespace apace

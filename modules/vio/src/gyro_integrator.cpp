// Gyroscope rotation between two times (see gyro_integrator.hpp).
#include "apace/vio/gyro_integrator.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace apace {
namespace {

Eigen::Matrix3d exp_rotation(const Eigen::Vector3d& w) {
  const double a = w.norm();
  return a > 0 ? Eigen::AngleAxisd(a, w / a).toRotationMatrix() : Eigen::Matrix3d::Identity();
}

}  // namespace

GyroIntegrator::GyroIntegrator(std::size_t capacity, double max_gap_s)
    : ring_(std::max<std::size_t>(capacity, 2)), max_gap_s_(max_gap_s) {}

Status GyroIntegrator::add(double t_s, const Eigen::Vector3d& rate_body_radps) {
  if (!std::isfinite(t_s) || !rate_body_radps.allFinite())
    return make_error(ErrorCode::kInvalidArgument, "gyro: non-finite sample");
  if (size_ > 0 && t_s <= at(size_ - 1).t_s)
    return make_error(ErrorCode::kInvalidArgument, "gyro: sample time not after the previous one");
  if (size_ == ring_.size()) head_ = (head_ + 1) % ring_.size(), --size_;
  ring_[(head_ + size_) % ring_.size()] = GyroSample{t_s, rate_body_radps};
  ++size_;
  return {};
}

Eigen::Vector3d GyroIntegrator::rate_at(std::size_t i, double t_s) const noexcept {
  const GyroSample &a = at(i), &b = at(i + 1);
  const double u = std::clamp((t_s - a.t_s) / (b.t_s - a.t_s), 0.0, 1.0);
  return (1.0 - u) * a.rate_body_radps + u * b.rate_body_radps;
}

std::optional<Eigen::Matrix3d> GyroIntegrator::rotation(double t0_s, double t1_s) const {
  if (size_ < 2 || !(t1_s >= t0_s)) return std::nullopt;
  if (at(0).t_s > t0_s + max_gap_s_ || at(size_ - 1).t_s < t1_s - max_gap_s_) return std::nullopt;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  // Pieces [max(t0, s_i), min(t1, s_i+1)] between consecutive samples; beyond the first or
  // last sample (within max_gap_s) the nearest sample's rate holds.
  double t = t0_s;
  const double first = at(0).t_s;
  if (t < first) {
    const double end = std::min(first, t1_s);
    R = exp_rotation((end - t) * at(0).rate_body_radps);
    t = end;
  }
  for (std::size_t i = 0; i + 1 < size_ && t < t1_s; ++i) {
    const GyroSample &a = at(i), &b = at(i + 1);
    if (b.t_s - a.t_s > max_gap_s_ && b.t_s > t && a.t_s < t1_s) return std::nullopt;
    if (b.t_s <= t) continue;
    const double end = std::min(b.t_s, t1_s);
    const Eigen::Vector3d mid = 0.5 * (rate_at(i, t) + rate_at(i, end));
    R = R * exp_rotation((end - t) * mid);
    t = end;
  }
  if (t < t1_s) R = R * exp_rotation((t1_s - t) * at(size_ - 1).rate_body_radps);
  return R;
}

void GyroIntegrator::discard_before(double t_s) noexcept {
  while (size_ >= 2 && at(1).t_s <= t_s) head_ = (head_ + 1) % ring_.size(), --size_;
}

}  // namespace apace

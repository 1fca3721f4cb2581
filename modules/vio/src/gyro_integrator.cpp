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

GyroIntegrator::GyroIntegrator(std::size_t capacity, double max_gap_s) : ring_(capacity), max_gap_s_(max_gap_s) {}

Status GyroIntegrator::add(double t_s, const Eigen::Vector3d& rate_body_radps) {
  if (!std::isfinite(t_s) || !rate_body_radps.allFinite())
    return make_error(ErrorCode::kInvalidArgument, "gyro: non-finite sample");
  if (!ring_.push(GyroSample{t_s, rate_body_radps}))
    return make_error(ErrorCode::kInvalidArgument, "gyro: sample time not after the previous one");
  return {};
}

Eigen::Vector3d GyroIntegrator::rate_at(std::size_t i, double t_s) const noexcept {
  const GyroSample &a = ring_.at(i), &b = ring_.at(i + 1);
  const double u = std::clamp((t_s - a.t_s) / (b.t_s - a.t_s), 0.0, 1.0);
  return (1.0 - u) * a.rate_body_radps + u * b.rate_body_radps;
}

std::optional<Eigen::Matrix3d> GyroIntegrator::rotation(double t0_s, double t1_s) const {
  if (!ring_.covers(t0_s, t1_s, max_gap_s_)) return std::nullopt;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  // Pieces [max(t0, s_i), min(t1, s_i+1)] between consecutive samples; beyond the first or
  // last sample (within max_gap_s) the nearest sample's rate holds.
  double t = t0_s;
  const double first = ring_.at(0).t_s;
  if (t < first) {
    const double end = std::min(first, t1_s);
    R = exp_rotation((end - t) * ring_.at(0).rate_body_radps);
    t = end;
  }
  for (std::size_t i = 0; i + 1 < ring_.size() && t < t1_s; ++i) {
    const double next = ring_.at(i + 1).t_s;
    if (next <= t) continue;
    const double end = std::min(next, t1_s);
    const Eigen::Vector3d mid = 0.5 * (rate_at(i, t) + rate_at(i, end));
    R = R * exp_rotation((end - t) * mid);
    t = end;
  }
  if (t < t1_s) R = R * exp_rotation((t1_s - t) * ring_.at(ring_.size() - 1).rate_body_radps);
  return R;
}

}  // namespace apace

#include "apace/guidance/plan_start.hpp"

#include <cmath>

#include "apace/guidance/trajectory_sampler.hpp"

namespace apace::guidance {

PlanStart plan_start(const TrajectoryView* current, const VehicleState& odom, std::uint64_t t0_ns,
                     double max_start_deviation_m, PlanRequest& req) noexcept {
  const Eigen::Vector3d odom_p(odom.position_m[0], odom.position_m[1], odom.position_m[2]);
  PlanStart out;
  if (current == nullptr) {
    req.start.position_m = odom_p;
    req.start.velocity_mps = Eigen::Vector3d(odom.velocity_mps[0], odom.velocity_mps[1], odom.velocity_mps[2]);
    req.start.acceleration_mps2.setZero();
    req.start_yaw_rad = odom.yaw_rad;
    req.start_yaw_rate_radps = 0.0;
    return out;
  }
  const TrajectorySample at_odom = sample_trajectory(*current, odom.stamp_ns);
  const Eigen::Vector3d offset =
      odom_p - Eigen::Vector3d(at_odom.position_m[0], at_odom.position_m[1], at_odom.position_m[2]);
  out.deviation_m = offset.norm();
  out.restart = out.deviation_m > max_start_deviation_m;
  const TrajectorySample s = sample_trajectory(*current, t0_ns);
  req.start.position_m = Eigen::Vector3d(s.position_m[0], s.position_m[1], s.position_m[2]);
  if (out.restart) req.start.position_m += offset;
  req.start.velocity_mps = Eigen::Vector3d(s.velocity_mps[0], s.velocity_mps[1], s.velocity_mps[2]);
  req.start.acceleration_mps2 = Eigen::Vector3d(s.acceleration_mps2[0], s.acceleration_mps2[1], s.acceleration_mps2[2]);
  req.start_yaw_rad = s.has_yaw ? s.yaw_rad : odom.yaw_rad;
  req.start_yaw_rate_radps = s.has_yaw ? s.yaw_rate_radps : 0.0;
  return out;
}

}  // namespace apace::guidance

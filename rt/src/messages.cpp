#include "apace/rt/messages.hpp"

#include <cmath>

namespace apace::rt {

std::string_view rejection_name(Rejection r) noexcept {
  switch (r) {
    case Rejection::kNone: return "none";
    case Rejection::kVersion: return "wrong_version";
    case Rejection::kNonFinite: return "non_finite";
    case Rejection::kRange: return "out_of_range";
  }
  return "?";
}

namespace {
template <class T, std::size_t N>
bool finite(const T (&a)[N], std::size_t n = N) noexcept {
  for (std::size_t i = 0; i < n && i < N; ++i)
    if (!std::isfinite(a[i])) return false;
  return true;
}
bool finite(double v) noexcept { return std::isfinite(v); }
}  // namespace

void stamp(msg::Header& h, std::uint8_t frame, std::uint64_t seq, std::uint64_t stamp_ns) noexcept {
  h.version = msg::kVersion;
  h.frame = frame;
  h.seq = seq;
  h.stamp_ns = stamp_ns;
}

double yaw_rad(const msg::Odometry& o) noexcept {
  const double x = o.orientation_xyzw[0], y = o.orientation_xyzw[1], z = o.orientation_xyzw[2],
               w = o.orientation_xyzw[3];
  return std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
}

Rejection check(const msg::Odometry& m) noexcept {
  if (m.header.version != msg::kVersion) return Rejection::kVersion;
  if (!finite(m.position_m) || !finite(m.orientation_xyzw) || !finite(m.velocity_mps) ||
      !finite(m.angular_velocity_radps) || !finite(m.pose_covariance) || !finite(m.velocity_covariance))
    return Rejection::kNonFinite;
  const double qn = m.orientation_xyzw[0] * m.orientation_xyzw[0] + m.orientation_xyzw[1] * m.orientation_xyzw[1] +
                    m.orientation_xyzw[2] * m.orientation_xyzw[2] + m.orientation_xyzw[3] * m.orientation_xyzw[3];
  if (std::abs(qn - 1.0) > 1e-3 || m.estimator_state > 3) return Rejection::kRange;
  return Rejection::kNone;
}

Rejection check(const msg::Goal& m) noexcept {
  if (m.header.version != msg::kVersion) return Rejection::kVersion;
  if (!finite(m.position_m) || !finite(m.yaw_rad)) return Rejection::kNonFinite;
  if (m.command > 2) return Rejection::kRange;
  return Rejection::kNone;
}

Rejection check(const msg::Trajectory& m) noexcept {
  if (m.header.version != msg::kVersion) return Rejection::kVersion;
  if (m.num_position_points < 4 || m.num_position_points > msg::kMaxControlPoints ||
      m.num_yaw_points > msg::kMaxControlPoints || (m.num_yaw_points != 0 && m.num_yaw_points != m.num_position_points))
    return Rejection::kRange;
  if (!finite(m.knot_span_s) || !finite(m.position_m, 3u * m.num_position_points) || !finite(m.yaw_rad, m.num_yaw_points))
    return Rejection::kNonFinite;
  if (!(m.knot_span_s > 1e-4 && m.knot_span_s < 100.0)) return Rejection::kRange;
  return Rejection::kNone;
}

Rejection check(const msg::Setpoint& m) noexcept {
  if (m.header.version != msg::kVersion) return Rejection::kVersion;
  if (!finite(m.position_m) || !finite(m.velocity_mps) || !finite(m.acceleration_mps2) || !finite(m.yaw_rad) ||
      !finite(m.yaw_rate_radps))
    return Rejection::kNonFinite;
  if (m.mode > 3) return Rejection::kRange;
  return Rejection::kNone;
}

Rejection check(const msg::Features& m) noexcept {
  if (m.header.version != msg::kVersion) return Rejection::kVersion;
  if (m.count > msg::kMaxFeatures) return Rejection::kRange;
  for (std::uint32_t i = 0; i < m.count; ++i) {
    const auto& f = m.features[i];
    if (!std::isfinite(f.u_px) || !std::isfinite(f.v_px) || !std::isfinite(f.disparity_px)) return Rejection::kNonFinite;
  }
  return Rejection::kNone;
}

Rejection check(const msg::Landmarks& m) noexcept {
  if (m.header.version != msg::kVersion) return Rejection::kVersion;
  if (m.count > msg::kMaxLandmarks || m.batches == 0 || m.batch >= m.batches) return Rejection::kRange;
  for (std::uint32_t i = 0; i < m.count; ++i) {
    const auto& l = m.landmarks[i];
    if (!finite(l.position_m) || !std::isfinite(l.depth_sigma_m) || !std::isfinite(l.reprojection_px))
      return Rejection::kNonFinite;
    if (l.depth_sigma_m < 0 || l.reprojection_px < 0) return Rejection::kRange;
  }
  return Rejection::kNone;
}

Rejection check(const msg::Imu& m) noexcept {
  if (m.header.version != msg::kVersion) return Rejection::kVersion;
  if (m.header.frame != msg::kFrameBodyFlu || m.count > msg::kMaxImuSamples) return Rejection::kRange;
  for (std::uint32_t i = 0; i < m.count; ++i) {
    const auto& s = m.samples[i];
    if (!finite(s.angular_velocity_radps) || !finite(s.linear_acceleration_mps2)) return Rejection::kNonFinite;
    if (s.stamp_ns == 0 || (i > 0 && s.stamp_ns <= m.samples[i - 1].stamp_ns)) return Rejection::kRange;
    for (int d = 0; d < 3; ++d)
      if (std::abs(s.angular_velocity_radps[d]) > msg::kMaxImuRate_radps ||
          std::abs(s.linear_acceleration_mps2[d]) > msg::kMaxImuAcceleration_mps2)
        return Rejection::kRange;
  }
  return Rejection::kNone;
}

Rejection check(const msg::CameraFrames& m) noexcept {
  if (m.header.version != msg::kVersion) return Rejection::kVersion;
  if (m.width_px != msg::kImageWidthPx || m.height_px != msg::kImageHeightPx) return Rejection::kRange;
  return Rejection::kNone;
}

Rejection check(const msg::AutopilotStatus& m) noexcept {
  if (m.header.version != msg::kVersion) return Rejection::kVersion;
  if (m.link > 2 || m.link_state > 3) return Rejection::kRange;
  return Rejection::kNone;
}

Rejection check(const msg::FlightState& m) noexcept {
  if (m.header.version != msg::kVersion) return Rejection::kVersion;
  if (m.state > 5 || m.previous_state > 5) return Rejection::kRange;
  return Rejection::kNone;
}

}  // namespace apace::rt

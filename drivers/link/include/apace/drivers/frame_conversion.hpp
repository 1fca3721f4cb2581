#pragma once
// The one place where the project's frames (world ENU: x east, y north, z up; body FLU: x
// forward, y left, z up; yaw from east towards north) meet the autopilot's frames (world NED:
// x north, y east, z down; body FRD: x forward, y right, z down; yaw from north towards east).
// Every conversion is its own inverse.
#include <array>
#include <cmath>

namespace apace::drivers {

using Vec3 = std::array<double, 3>;

inline Vec3 enu_to_ned(const Vec3& v) noexcept { return {v[1], v[0], -v[2]}; }
inline Vec3 ned_to_enu(const Vec3& v) noexcept { return {v[1], v[0], -v[2]}; }
inline Vec3 flu_to_frd(const Vec3& v) noexcept { return {v[0], -v[1], -v[2]}; }
inline Vec3 frd_to_flu(const Vec3& v) noexcept { return {v[0], -v[1], -v[2]}; }

// Angle wrapped into (-pi, pi].
inline double wrap_pi(double a) noexcept {
  const double two_pi = 2.0 * M_PI;
  a = std::fmod(a, two_pi);
  if (a <= -M_PI) a += two_pi;
  if (a > M_PI) a -= two_pi;
  return a;
}
// Heading: ENU yaw (from east, counter-clockwise seen from above) to NED yaw (from north,
// clockwise seen from above) and back; yaw rates change sign.
inline double yaw_enu_to_ned(double yaw_enu_rad) noexcept { return wrap_pi(M_PI / 2.0 - yaw_enu_rad); }
inline double yaw_ned_to_enu(double yaw_ned_rad) noexcept { return wrap_pi(M_PI / 2.0 - yaw_ned_rad); }
inline double yaw_rate_enu_to_ned(double rate_radps) noexcept { return -rate_radps; }
inline double yaw_rate_ned_to_enu(double rate_radps) noexcept { return -rate_radps; }

}  // namespace apace::drivers

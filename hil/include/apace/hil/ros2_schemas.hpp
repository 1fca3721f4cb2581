#pragma once
// ros2msg schema texts of the message set, generated at build time from rt/msg/ros2/*.msg
// (hil/cmake/ros2_schemas.cmake): each type's .msg text with its apace_msgs dependencies
// appended after "====...\nMSG: apace_msgs/<Type>" lines.
#include <span>
#include <string_view>

namespace apace::hil {

struct Ros2Schema {
  std::string_view type;  // "Odometry"
  std::string_view text;
};
std::span<const Ros2Schema> ros2_schemas() noexcept;

}  // namespace apace::hil

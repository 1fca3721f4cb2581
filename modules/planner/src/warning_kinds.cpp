// The planners' warning texts, classified (keep in step with the push_back sites in
// position_pipeline.cpp, plan_stages.cpp, apace_planner.cpp and paw_planner.cpp).
#include "apace/planner/planner.hpp"

namespace apace {

std::string_view warning_kind(std::string_view w) noexcept {
  const auto has = [&](std::string_view part) { return w.find(part) != std::string_view::npos; };
  if (w.starts_with("start or goal is")) return "relaxed_clearance";
  if (w.starts_with("position optimization gave no valid trajectory")) return "frontend_trajectory";
  if (has("velocity-direction yaw")) return "velocity_yaw";
  if (w.starts_with("yaw optimization not usable")) return "unoptimized_yaw";
  if (w.starts_with("yaw search")) return "yaw_search";
  if (w.starts_with("empty feature cloud")) return "empty_features";
  if (w.starts_with("PAW yaw")) return "paw_yaw";
  return "other";
}

}  // namespace apace

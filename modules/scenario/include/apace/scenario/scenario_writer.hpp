#pragma once
// Writes a Scenario as a version-1 scenario file (scenarios/README.md) that load_scenario
// reads back to the same scenario: numbers in their shortest round-trip form, features as
// the density and seed they are sampled from (or the features file, as given).
#include <string>
#include <string_view>

#include "apace/core/error.hpp"
#include "apace/scenario/scenario.hpp"

namespace apace {

// `comment` (may be empty) is written first, each of its lines behind "# ".
std::string format_scenario_yaml(const Scenario& scenario, std::string_view comment = {});

Status write_scenario_file(const std::string& path, const Scenario& scenario, std::string_view comment = {});

}  // namespace apace

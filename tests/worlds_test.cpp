// The world generator (modules/worlds) and the scenario writer (modules/scenario): seeded,
// within the stated ranges, solvable, and written files read back to the same world.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <set>
#include <vector>

#include "apace/scenario/exact_geometry.hpp"
#include "apace/scenario/scenario_writer.hpp"
#include "apace/worlds/world_generator.hpp"

namespace apace {
namespace {

TEST(WorldGenerator, SameSeedSameWorldOtherSeedOtherWorld) {
  for (const WorldFamily f : all_families()) {
    const auto a = generate_world(f, 5);
    const auto b = generate_world(f, 5);
    const auto c = generate_world(f, 6);
    ASSERT_TRUE(a && b && c) << family_name(f);
    EXPECT_EQ(format_scenario_yaml(a->scenario), format_scenario_yaml(b->scenario)) << family_name(f);
    EXPECT_EQ(a->scenario.features, b->scenario.features);
    EXPECT_NE(format_scenario_yaml(a->scenario), format_scenario_yaml(c->scenario)) << family_name(f);
  }
}

TEST(WorldGenerator, WorldsKeepTheStatedRangesAndTheirEndpointsClear) {
  const WorldGenConfig config;
  int mid_flight = 0, worlds = 0;
  std::set<std::string> names;
  for (const WorldFamily f : all_families()) {
    for (std::uint64_t seed = 1; seed <= 6; ++seed) {
      const auto w = generate_world(f, seed, config);
      ASSERT_TRUE(w) << w.error().message;
      const Scenario& s = w->scenario;
      ++worlds;
      names.insert(s.name);
      EXPECT_GE(s.v_max_mps, 2.0);
      EXPECT_LE(s.v_max_mps, 6.0);
      EXPECT_GE(s.feature_density_per_m2, 5.0);
      EXPECT_LE(s.feature_density_per_m2, 80.0);
      EXPECT_GT(w->path_length_m, 0.9 * (s.goal_position_m - s.start_position_m).norm());
      const ExactGeometry g(s);
      EXPECT_GE(g.distance(s.start_position_m), config.clearance_m + config.endpoint_margin_m) << s.name;
      EXPECT_GE(g.distance(s.goal_position_m), config.clearance_m + config.endpoint_margin_m) << s.name;
      EXPECT_LE(s.start_velocity_mps.norm(), 0.7 * s.v_max_mps + 1e-9);
      EXPECT_LE(s.start_acceleration_mps2.norm(), 0.2 * s.a_max_mps2 + 1e-9);
      if (!s.start_velocity_mps.isZero(0.0)) ++mid_flight;
      // Features only on textured surfaces; a textured world has some.
      const bool textured = s.walls_texture != Texture::kNone ||
                            std::any_of(s.obstacles.begin(), s.obstacles.end(),
                                        [](const BoxObstacle& b) { return b.texture != Texture::kNone; });
      EXPECT_EQ(!s.features.empty(), textured) << s.name;
    }
  }
  EXPECT_EQ(names.size(), static_cast<size_t>(worlds));
  EXPECT_GT(mid_flight, worlds / 4);
  EXPECT_LT(mid_flight, worlds);
}

TEST(WorldGenerator, WrittenWorldsReadBackToTheSameScenario) {
  for (const WorldFamily f : all_families()) {
    const auto w = generate_world(f, 3);
    ASSERT_TRUE(w);
    const std::string text = format_scenario_yaml(w->scenario, "a comment\nover two lines");
    auto back = parse_scenario(text, "generated.yaml", "");
    ASSERT_TRUE(back) << back.error().message;
    const Scenario& a = w->scenario;
    const Scenario& b = *back;
    EXPECT_EQ(b.name, a.name);
    EXPECT_EQ(b.world_min_m, a.world_min_m);
    EXPECT_EQ(b.world_max_m, a.world_max_m);
    ASSERT_EQ(b.obstacles.size(), a.obstacles.size());
    for (size_t i = 0; i < a.obstacles.size(); ++i) {
      EXPECT_EQ(b.obstacles[i].name, a.obstacles[i].name);
      EXPECT_EQ(b.obstacles[i].center_m, a.obstacles[i].center_m);
      EXPECT_EQ(b.obstacles[i].size_m, a.obstacles[i].size_m);
      EXPECT_EQ(b.obstacles[i].yaw_rad, a.obstacles[i].yaw_rad);
      EXPECT_EQ(b.obstacles[i].texture, a.obstacles[i].texture);
    }
    EXPECT_EQ(b.start_position_m, a.start_position_m);
    EXPECT_EQ(b.start_velocity_mps, a.start_velocity_mps);
    EXPECT_EQ(b.start_acceleration_mps2, a.start_acceleration_mps2);
    EXPECT_EQ(b.goal_position_m, a.goal_position_m);
    EXPECT_EQ(b.v_max_mps, a.v_max_mps);
    EXPECT_EQ(b.features, a.features);  // resampled from the same density and seed
    EXPECT_EQ(format_scenario_yaml(b), format_scenario_yaml(a));
  }
}

TEST(WorldGenerator, UnknownFamiliesAndBadConfigsAreErrors) {
  const auto f = parse_family("jungle");
  ASSERT_FALSE(f);
  EXPECT_NE(f.error().message.find("jungle"), std::string::npos);
  EXPECT_NE(f.error().message.find("pillar_forest"), std::string::npos);
  for (const WorldFamily fam : all_families()) EXPECT_EQ(*parse_family(family_name(fam)), fam);
  WorldGenConfig bad;
  bad.v_min_mps = 7.0;  // above v_max_mps
  EXPECT_EQ(generate_world(WorldFamily::kSlalom, 1, bad).error().code, ErrorCode::kInvalidArgument);
  WorldGenConfig impossible;
  impossible.clearance_m = 3.0;  // wider than any generated room allows
  impossible.max_attempts = 3;
  const auto none = generate_world(WorldFamily::kRoomsDoors, 1, impossible);
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, ErrorCode::kUnreachable);
}

TEST(ScenarioWriter, QuotesNamesAndWritesOptionalStartMotionOnlyWhenSet) {
  Scenario s;
  s.name = "a \"quoted\" name";
  s.obstacles.push_back(BoxObstacle{"box: one", Eigen::Vector3d(0.5, 0.5, 0.5), Eigen::Vector3d(0.2, 0.2, 0.2), 0.1,
                                    Texture::kGrid});
  s.feature_density_per_m2 = 2.0;
  const std::string at_rest = format_scenario_yaml(s);
  EXPECT_EQ(at_rest.find("velocity_mps"), std::string::npos);
  auto back = parse_scenario(at_rest, "t.yaml", "");
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->name, s.name);
  EXPECT_EQ(back->obstacles.at(0).name, "box: one");
  s.start_velocity_mps = Eigen::Vector3d(1.0, -0.5, 0.0);
  back = parse_scenario(format_scenario_yaml(s), "t.yaml", "");
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->start_velocity_mps, s.start_velocity_mps);
}

}  // namespace
}  // namespace apace

namespace apace {
namespace {

// Equal text, except that numbers may differ in their last bits: the draws are the same on
// every architecture (modules/worlds is built without FMA contraction), but a mid-flight start's
// direction comes from A* and the map (other modules), which an aarch64 build computes with
// fused multiply-adds.
void expect_same_but_last_bits(const std::string& a, const std::string& b, const std::string& what) {
  const auto tokens = [](const std::string& t) {
    std::vector<std::string> out;
    std::string cur;
    for (const char c : t) {
      if (std::isspace(static_cast<unsigned char>(c)) || c == ',' || c == '[' || c == ']' || c == '{' || c == '}') {
        if (!cur.empty()) out.push_back(cur);
        cur.clear();
      } else {
        cur += c;
      }
    }
    if (!cur.empty()) out.push_back(cur);
    return out;
  };
  const auto ta = tokens(a), tb = tokens(b);
  ASSERT_EQ(ta.size(), tb.size()) << what;
  for (size_t i = 0; i < ta.size(); ++i) {
    if (ta[i] == tb[i]) continue;
    char* ea = nullptr;
    char* eb = nullptr;
    const double va = std::strtod(ta[i].c_str(), &ea), vb = std::strtod(tb[i].c_str(), &eb);
    ASSERT_TRUE(*ea == '\0' && *eb == '\0') << what << ": '" << ta[i] << "' against '" << tb[i] << "'";
    EXPECT_NEAR(va, vb, 1e-12 * std::max(1.0, std::abs(va))) << what << " token " << i;
  }
}

// scenarios/worlds/ holds apace-worlds' own output: regenerating each file from its family and
// seed gives it back (a generator change shows up here, not as a silent drift).
TEST(WorldGenerator, CommittedWorldsAreTheGeneratorsOutput) {
  int checked = 0;
  for (const WorldFamily f : all_families()) {
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      const std::string path = std::string(APACE_SOURCE_DIR) + "/scenarios/worlds/" + world_file_name(f, seed);
      std::ifstream in(path);
      if (!in) continue;
      const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      const auto w = generate_world(f, seed);
      ASSERT_TRUE(w);
      const std::string comment =
          "Generated by apace-worlds: family " + std::string(family_name(f)) + ", seed " + std::to_string(seed) + ".";
      expect_same_but_last_bits(text, format_scenario_yaml(w->scenario, comment), path);
      ++checked;
    }
  }
  EXPECT_EQ(checked, static_cast<int>(all_families().size()));  // one per family
}

}  // namespace
}  // namespace apace

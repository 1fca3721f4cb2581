// The world suite (apace-suite's library) on a small deterministic set: 3 worlds per family,
// iteration budgets only. Every ok plan is valid on the exact geometry, the same options give
// the same rows, and the summary counts what the rows say.
#include <gtest/gtest.h>

#include "apace/app/world_suite.hpp"

namespace apace {
namespace {

SuiteOptions small_suite() {
  SuiteOptions o;
  o.families.assign(all_families().begin(), all_families().end());
  o.worlds_per_family = 3;
  o.seed = 1;
  o.planners = {"pag", "apace"};
  o.modes = {"budgets"};
  return o;
}

TEST(WorldSuite, EveryOkPlanIsValidOnTheExactGeometryAndRunsAreReproducible) {
  const SuiteOptions o = small_suite();
  const auto rows = run_world_suite(o);
  ASSERT_TRUE(rows) << rows.error().message;
  ASSERT_EQ(rows->size(), all_families().size() * 3 * 2);
  int planned = 0;
  for (const SuiteRow& r : *rows) {
    planned += r.planned ? 1 : 0;
    if (r.planned) {
      EXPECT_TRUE(r.valid) << r.planner << " " << r.world_file << ": " << r.violations.front();
    }
    if (r.valid) {
      EXPECT_GE(r.min_clearance_exact_m, o.config.validation.min_clearance_m);
    }
  }
  EXPECT_GE(planned, static_cast<int>(rows->size()) / 4);  // the property was exercised
  // Iteration budgets only: the same worlds give the same plans (times aside), here for two
  // families run again on their own, two worlds at a time.
  SuiteOptions again = o;
  again.families = {WorldFamily::kBoxPiles, WorldFamily::kTexturelessPanels};
  again.jobs = 2;
  const auto rerun = run_world_suite(again);
  ASSERT_TRUE(rerun);
  for (const SuiteRow& b : *rerun) {
    const auto a = std::find_if(rows->begin(), rows->end(), [&](const SuiteRow& r) {
      return r.world_file == b.world_file && r.planner == b.planner;
    });
    ASSERT_NE(a, rows->end());
    EXPECT_EQ(a->status, b.status) << b.world_file;
    EXPECT_EQ(a->length_m, b.length_m) << b.world_file;
    EXPECT_EQ(a->min_clearance_exact_m, b.min_clearance_exact_m) << b.world_file;
    EXPECT_EQ(a->mean_covisible, b.mean_covisible) << b.world_file;
  }
}

TEST(WorldSuite, TheSummaryCountsWhatTheRowsSay) {
  SuiteOptions o = small_suite();
  o.families = {WorldFamily::kTexturelessPanels, WorldFamily::kPillarForest};
  o.worlds_per_family = 2;
  const auto rows = run_world_suite(o);
  ASSERT_TRUE(rows);
  const auto groups = summarize_suite(*rows, o);
  ASSERT_EQ(groups.size(), 2u * 3u);  // planners x (all + 2 families)
  for (const SuiteGroup& g : groups) {
    int worlds = 0, valid = 0;
    for (const SuiteRow& r : *rows) {
      if (r.planner == g.planner && (g.family == "all" || r.family == g.family)) {
        ++worlds;
        valid += r.valid ? 1 : 0;
      }
    }
    EXPECT_EQ(g.worlds, worlds) << g.planner << " " << g.family;
    EXPECT_EQ(g.valid, valid) << g.planner << " " << g.family;
    int outcomes = 0;
    for (const auto& [k, n] : g.outcomes) outcomes += n;
    EXPECT_EQ(outcomes, worlds);
    if (g.planner == "pag" && g.worlds > 0) {
      EXPECT_DOUBLE_EQ(g.time_ratio_to_pag_p50, 1.0);
    }
  }
  const MachineInfo machine = machine_info();
  const std::string json = suite_json(*rows, groups, o, machine);
  const std::string table = suite_table_md(*rows, groups, o, machine);
  EXPECT_NE(json.find("\"failures\""), std::string::npos);
  EXPECT_NE(table.find("textureless_panels"), std::string::npos);
  for (const SuiteRow& r : *rows) {
    if (!r.valid) {
      EXPECT_NE(table.find(r.world_file), std::string::npos) << "failure not listed: " << r.world_file;
    }
  }
}

TEST(WorldSuite, RejectsAnUnknownMode) {
  SuiteOptions o = small_suite();
  o.modes = {"fastest"};
  const auto rows = run_world_suite(o);
  ASSERT_FALSE(rows);
  EXPECT_NE(rows.error().message.find("fastest"), std::string::npos);
}

}  // namespace
}  // namespace apace

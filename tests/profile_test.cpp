// apace-profile's reductions: percentiles, per-stage collection and baseline comparison.
#include <gtest/gtest.h>

#include "apace/app/json_writer.hpp"
#include "apace/app/profile.hpp"

namespace apace {
namespace {

TEST(Percentiles, NearestRankOnAKnownSample) {
  std::vector<double> v;
  for (int i = 100; i >= 1; --i) v.push_back(i);  // unsorted on purpose
  const Percentiles p = percentiles(v);
  EXPECT_DOUBLE_EQ(p.p50, 50.0);
  EXPECT_DOUBLE_EQ(p.p90, 90.0);
  EXPECT_DOUBLE_EQ(p.p99, 99.0);
  EXPECT_DOUBLE_EQ(p.max, 100.0);
  EXPECT_DOUBLE_EQ(p.mean, 50.5);
  const Percentiles one = percentiles({7.0});
  EXPECT_DOUBLE_EQ(one.p50, 7.0);
  EXPECT_DOUBLE_EQ(one.p99, 7.0);
  const Percentiles none = percentiles({});
  EXPECT_DOUBLE_EQ(none.max, 0.0);
}

PlanResult fake_result(double total_s, bool ok) {
  PlanResult r;
  r.summary.status = ok ? ErrorCode::kOk : ErrorCode::kInfeasible;
  r.summary.planning_time_s = total_s;
  r.has_trajectory = ok;
  r.summary.stages.push_back(StageSummary{"frontend", true, 0.25 * total_s, 100, "done"});
  r.summary.stages.push_back(StageSummary{"position", true, 0.75 * total_s, 150, "max_iterations"});
  return r;
}

TEST(PlannerProfile, CountsFailuresMissesAndStages) {
  PlannerProfile p;
  p.planner = "apace";
  p.deadline_s = 0.25;
  p.add(fake_result(0.02, true), 0.018);
  p.add(fake_result(0.30, true), 0.1);
  p.add(fake_result(0.01, false), 0.01);
  EXPECT_EQ(p.failed, 1);
  ASSERT_EQ(p.failed_by_status.size(), 1u);
  EXPECT_EQ(p.failed_by_status[0].first, "infeasible");
  EXPECT_EQ(p.failed_by_status[0].second, 1);
  EXPECT_EQ(p.deadline_misses, 1);
  ASSERT_EQ(p.stages.size(), 2u);
  EXPECT_EQ(p.stages[1].name, "position");
  EXPECT_EQ(p.stages[1].time_ms.size(), 3u);
  EXPECT_DOUBLE_EQ(p.stages[1].time_ms[1], 225.0);
  EXPECT_DOUBLE_EQ(p.stages[0].iterations[0], 100.0);
}

std::string profile_json(double scale) {
  PlannerProfile p;
  p.planner = "pag";
  for (int i = 1; i <= 50; ++i) p.add(fake_result(scale * 1e-3 * i, true), scale * 0.8e-3 * i);
  JsonWriter json;
  write_profile_json(json, MachineInfo{"x86_64", "test cpu", 2}, "room.yaml", {p});
  return json.str();
}

TEST(CompareProfiles, SameProfileHasNoRegression) {
  const std::string j = profile_json(1.0);
  auto cmp = compare_profiles(j, j, 0.2);
  ASSERT_TRUE(cmp) << cmp.error().message;
  ASSERT_FALSE(cmp->empty());
  for (const FigureComparison& f : *cmp) {
    EXPECT_DOUBLE_EQ(f.ratio, 1.0) << f.figure;
    EXPECT_FALSE(f.regressed) << f.figure;
  }
}

TEST(CompareProfiles, SlowerBeyondTheThresholdIsARegressionNamingTheFigure) {
  auto cmp = compare_profiles(profile_json(1.0), profile_json(1.5), 0.2);
  ASSERT_TRUE(cmp) << cmp.error().message;
  bool p50 = false;
  for (const FigureComparison& f : *cmp) {
    EXPECT_NEAR(f.ratio, 1.5, 1e-9) << f.figure;
    EXPECT_EQ(f.regressed, f.judged) << f.figure;
    p50 = p50 || (f.figure == "pag plan_time_ms.p50" && f.regressed);
  }
  EXPECT_TRUE(p50);
  auto within = compare_profiles(profile_json(1.0), profile_json(1.1), 0.2);
  ASSERT_TRUE(within);
  for (const FigureComparison& f : *within) EXPECT_FALSE(f.regressed) << f.figure;
}

TEST(CompareProfiles, MalformedOrUnrelatedBaselinesAreErrors) {
  EXPECT_FALSE(compare_profiles("{\"planners\": [", profile_json(1.0), 0.2));
  EXPECT_FALSE(compare_profiles("{\"other\": 1}", profile_json(1.0), 0.2));
  EXPECT_FALSE(compare_profiles("{\"planners\": [{\"planner\": \"apace\"}]}", profile_json(1.0), 0.2));
  auto missing = compare_profiles("{\"planners\": [{\"planner\": \"pag\", \"plan_time_ms\": {\"p50\": 1}}]}",
                                  profile_json(1.0), 0.2);
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("plan_time_ms.p90"), std::string::npos);
}

}  // namespace
}  // namespace apace

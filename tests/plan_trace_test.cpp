// Plan and stage boundary tracing: a recording hook sees every plan and stage begin and end
// in order, with the summary's iterations and outcomes.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "apace/core/stage_trace.hpp"
#include "apace/planner/planner.hpp"
#include "apace/scenario/scenario.hpp"
#include "support/planner_configs.hpp"

namespace apace {
namespace {

struct Record {
  TraceEvent event;
  std::string name;
  int count;
  std::string outcome;
};
std::vector<Record>* g_records = nullptr;

void record(TraceEvent event, const char* name, int count, const char* outcome) noexcept {
  if (g_records != nullptr) g_records->push_back(Record{event, name, count, outcome});
}

class Recording : public ::testing::Test {
 protected:
  void SetUp() override {
    records_.reserve(64);
    g_records = &records_;
    previous_ = set_trace_hook(&record);
  }
  void TearDown() override {
    set_trace_hook(previous_);
    g_records = nullptr;
  }
  std::vector<Record> records_;
  TraceHook previous_ = nullptr;
};

std::vector<std::string> stage_names(const PlanSummary& s) {
  std::vector<std::string> out;
  for (const StageSummary& st : s.stages) out.push_back(st.name);
  return out;
}

TEST_F(Recording, EveryStageBeginsAndEndsInsideItsPlan) {
  auto scenario = load_scenario(std::string(APACE_SOURCE_DIR) + "/scenarios/paper_room.yaml");
  ASSERT_TRUE(scenario) << scenario.error().message;
  auto world = build_world(*scenario);
  ASSERT_TRUE(world);
  for (const char* name : {"pag", "apace"}) {
    SCOPED_TRACE(name);
    records_.clear();
    auto planner = make_planner(name, *world, testing::iteration_budgets_only());
    ASSERT_TRUE(planner);
    const PlanResult r = (*planner)->plan(testing::request_for(*scenario));
    ASSERT_TRUE(r.ok()) << r.summary.message;
    ASSERT_GE(records_.size(), 2u);
    EXPECT_EQ(records_.front().event, TraceEvent::kPlanBegin);
    EXPECT_EQ(records_.front().name, name);
    EXPECT_EQ(records_.back().event, TraceEvent::kPlanEnd);
    EXPECT_EQ(records_.back().outcome, "ok");
    // Between them: begin/end pairs, one per summary stage, in the summary's order.
    std::vector<std::string> traced;
    for (size_t i = 1; i + 1 < records_.size(); i += 2) {
      ASSERT_EQ(records_[i].event, TraceEvent::kStageBegin);
      ASSERT_EQ(records_[i + 1].event, TraceEvent::kStageEnd);
      ASSERT_EQ(records_[i].name, records_[i + 1].name);
      const StageSummary& st = r.summary.stages[traced.size()];
      EXPECT_EQ(records_[i + 1].count, st.iterations) << st.name;
      EXPECT_EQ(records_[i + 1].outcome, st.ended_by) << st.name;
      traced.push_back(records_[i].name);
    }
    EXPECT_EQ(records_.size() % 2, 0u);
    EXPECT_EQ(traced, stage_names(r.summary));
  }
}

TEST_F(Recording, AFailedPlanEndsWithItsStatus) {
  auto scenario = load_scenario(std::string(APACE_SOURCE_DIR) + "/scenarios/paper_room.yaml");
  ASSERT_TRUE(scenario);
  auto world = build_world(*scenario);
  ASSERT_TRUE(world);
  auto planner = make_planner("apace", *world, testing::iteration_budgets_only());
  ASSERT_TRUE(planner);
  PlanRequest req = testing::request_for(*scenario);
  req.goal_m = Eigen::Vector3d(100.0, 0.0, 1.0);  // outside the world
  const PlanResult r = (*planner)->plan(req);
  ASSERT_FALSE(r.ok());
  ASSERT_FALSE(records_.empty());
  EXPECT_EQ(records_.back().event, TraceEvent::kPlanEnd);
  EXPECT_EQ(records_.back().outcome, std::string(error_name(r.summary.status)));
}

TEST(TraceHook, RemovedHookIsNotCalled) {
  std::vector<Record> records;
  g_records = &records;
  const TraceHook previous = set_trace_hook(&record);
  EXPECT_EQ(set_trace_hook(nullptr), &record);
  trace(TraceEvent::kStageBegin, "frontend");
  EXPECT_TRUE(records.empty());
  set_trace_hook(previous);
  g_records = nullptr;
}

}  // namespace
}  // namespace apace

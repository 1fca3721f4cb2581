// apace-profile as a user runs it: a short profile of two planners, its files, and the
// baseline comparison's exit status.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>

#include "support/planner_configs.hpp"
#include "support/run_tool.hpp"

namespace {

namespace fs = std::filesystem;
using apace::testing::run_tool;

const std::string kScenario = std::string(APACE_SOURCE_DIR) + "/scenarios/paper_room.yaml";

std::string temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("apace_profile_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

std::string read(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(ApaceProfile, ProfilesTwoPlannersAndComparesAgainstABaseline) {
  const std::string out = temp_dir("run");
  // Iteration budgets only: every stage runs whatever the machine's load (or a sanitizer).
  const std::string cfg = out + "/budgets.yaml";
  std::ofstream(cfg) << apace::testing::kIterationBudgetsOnlyYaml;
  const auto r = run_tool("apace-profile", "--scenario " + kScenario + " --config " + cfg +
                                               " --planners pag,apace --plans 3 --no-plot --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\"planner\": \"pag\""), std::string::npos);
  EXPECT_NE(r.out.find("\"planner\": \"apace\""), std::string::npos);
  EXPECT_NE(r.out.find("\"yaw_search\""), std::string::npos);  // APACE's own stage
  EXPECT_NE(r.out.find("\"peak_rss_mb\""), std::string::npos);
  EXPECT_EQ(std::regex_search(r.out, std::regex("\"plans\": 3,")), true);
  EXPECT_EQ(std::regex_search(r.out, std::regex("\"deadline_misses\": [0-9]+")), true);
  const std::string saved = read(out + "/profile.json");
  EXPECT_EQ(saved, r.out);
  const std::string csv = read(out + "/plan_times.csv");
  EXPECT_EQ(csv.rfind("planner,stage,time_ms\n", 0), 0u);
  EXPECT_NE(csv.find("apace,plan,"), std::string::npos);

  // A baseline 1000x faster than anything real: every judged figure regressed -> exit 1.
  std::string fast = saved;
  const std::regex number("(\"(p50|p90|p99|max|mean)\": )([0-9.e+-]+)");
  fast = std::regex_replace(fast, number, "$1 0.001");
  const std::string base = out + "/fast.json";
  std::ofstream(base) << fast;
  const auto slow = run_tool("apace-profile", "--scenario " + kScenario + " --planners pag --plans 2 --compare " + base);
  EXPECT_EQ(slow.exit_code, 1) << slow.err;
  EXPECT_NE(slow.err.find("pag plan_time_ms.p50"), std::string::npos) << slow.err;
  EXPECT_NE(slow.err.find("REGRESSION"), std::string::npos);

  // A baseline far slower: no regression.
  std::string slow_base = std::regex_replace(saved, number, "$1 1e6");
  std::ofstream(out + "/slow.json") << slow_base;
  const auto ok = run_tool("apace-profile", "--scenario " + kScenario + " --planners pag --plans 2 --compare " + out + "/slow.json");
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
}

TEST(ApaceProfile, BadUsageIsExitTwoWithOneLine) {
  for (const std::string& args : {std::string("--plans 3"), "--scenario " + kScenario + " --plans zero",
                                 "--scenario " + kScenario + " --planners nope --plans 1",
                                 "--scenario " + kScenario + " --compare /nonexistent.json"}) {
    const auto r = run_tool("apace-profile", args);
    EXPECT_EQ(r.exit_code, 2) << args;
    EXPECT_EQ(r.err.rfind("apace-profile: ", 0), 0u) << r.err;
  }
}

}  // namespace

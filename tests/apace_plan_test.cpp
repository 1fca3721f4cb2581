// apace-plan as a user runs it: exit status, one clear stderr line on bad input, the JSON
// summary and the files written with --out.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "support/planner_configs.hpp"
#include "support/run_tool.hpp"

namespace {

namespace fs = std::filesystem;
using RunResult = apace::testing::ToolResult;

RunResult run(const std::string& args) { return apace::testing::run_tool("apace-plan", args); }

std::string temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("apace_plan_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

std::string write_file(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

size_t count_lines(const std::string& s) {
  size_t lines = 0;
  for (char c : s) lines += c == '\n';
  return lines;
}

const std::string kScenario = std::string(APACE_SOURCE_DIR) + "/scenarios/paper_room.yaml";

std::string room_with(const std::string& start, const std::string& goal, const std::string& obstacles) {
  return "version: 1\nname: t\nworld: {min_m: [0, 0, 0], max_m: [10, 6, 3], resolution_m: 0.1, walls_texture: none}\n"
         "obstacles: " + obstacles + "\nfeatures: {density_per_m2: 1.0, seed: 1}\n"
         "start: {position_m: " + start + ", yaw_rad: 0.0}\ngoal: {position_m: " + goal + "}\n"
         "limits: {v_max_mps: 2.0, a_max_mps2: 2.5}\n"
         "camera: {hfov_deg: 86.0, vfov_deg: 57.0, width_px: 640, height_px: 480, rate_hz: 20.0, depth_m: 5.0}\n";
}

TEST(ApacePlan, PlansThePaperRoomAndWritesItsOutputs) {
  const std::string out = temp_dir("paper_room");
  const std::string config = write_file(out, "config.yaml", apace::testing::kIterationBudgetsOnlyYaml);
  const RunResult r = run("--scenario " + kScenario + " --planner pag --config " + config + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* key : {"\"status\": \"ok\"", "\"warnings\"", "\"planner\": \"pag\"", "\"planning_time_s\"",
                          "\"stage_times_s\"", "\"iterations\"", "\"frontend\"", "\"position\"", "\"length_m\"",
                          "\"duration_s\"", "\"min_clearance_m\"", "\"max_speed_mps\"", "\"max_acc_mps2\""}) {
    EXPECT_NE(r.out.find(key), std::string::npos) << key;
  }
  std::ifstream csv(out + "/trajectory.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header, "t_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,ax_mps2,ay_mps2,az_mps2,yaw_rad,yaw_rate_radps");
  std::string line, last;
  int rows = 0;
  while (std::getline(csv, line)) {
    ++rows;
    last = line;
    ASSERT_EQ(line.find("nan"), std::string::npos) << line;
  }
  EXPECT_GT(rows, 500);  // a ~12 s flight at 100 Hz
  std::ifstream summary(out + "/summary.json");
  std::stringstream ss;
  ss << summary.rdbuf();
  EXPECT_EQ(ss.str(), r.out);
  EXPECT_TRUE(fs::exists(out + "/scene.json"));
  if (fs::exists("/usr/bin/python3")) {
    EXPECT_TRUE(fs::exists(out + "/plot.png")) << r.out;
    EXPECT_GT(fs::file_size(out + "/plot.png"), 10000u);
  }
}

TEST(ApacePlan, HelpAndVersionExitZero) {
  EXPECT_EQ(run("--help").exit_code, 0);
  const RunResult v = run("--version");
  EXPECT_EQ(v.exit_code, 0);
  EXPECT_NE(v.out.find("apace"), std::string::npos);
}

TEST(ApacePlan, UsageErrorsExitTwoWithOneLine) {
  const std::vector<std::string> cases = {"",
                                          "--scenario",
                                          "--bogus 1",
                                          "--scenario " + kScenario + " --planner nope",
                                          "--scenario /nonexistent.yaml",
                                          "--scenario " + kScenario + " --config /nonexistent.yaml"};
  for (const std::string& args : cases) {
    const RunResult r = run(args);
    EXPECT_EQ(r.exit_code, 2) << args;
    EXPECT_EQ(count_lines(r.err), 1u) << args << ": " << r.err;
    EXPECT_EQ(r.err.rfind("apace-plan: ", 0), 0u) << r.err;
  }
}

TEST(ApacePlan, MalformedYamlNamesTheFile) {
  const std::string dir = temp_dir("malformed");
  const std::string path = write_file(dir, "bad.yaml", "version: 1\nname: [unclosed\n");
  const RunResult r = run("--scenario " + path);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("bad.yaml"), std::string::npos) << r.err;
  EXPECT_EQ(count_lines(r.err), 1u);
}

TEST(ApacePlan, StartInsideAnObstacleFailsCleanly) {
  const std::string dir = temp_dir("start_in_box");
  const std::string path = write_file(
      dir, "s.yaml", room_with("[1.0, 3.0, 1.0]", "[9.0, 3.0, 1.0]",
                               "[{center_m: [1.0, 3.0, 1.0], size_m: [1.0, 1.0, 2.0], yaw_rad: 0.0, texture: none}]"));
  const RunResult r = run("--scenario " + path);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("\"status\": \"start_in_collision\""), std::string::npos) << r.out;
  EXPECT_EQ(count_lines(r.err), 1u);
}

TEST(ApacePlan, GoalOutsideTheWorldFailsCleanly) {
  const std::string dir = temp_dir("goal_out");
  const std::string path = write_file(dir, "s.yaml", room_with("[1.0, 3.0, 1.0]", "[12.0, 3.0, 1.0]", "[]"));
  const RunResult r = run("--scenario " + path);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("\"status\": \"goal_in_collision\""), std::string::npos) << r.out;
}

TEST(ApacePlan, UnreachableGoalFailsCleanly) {
  const std::string dir = temp_dir("unreachable");
  const std::string path = write_file(
      dir, "s.yaml", room_with("[1.0, 3.0, 1.0]", "[9.0, 3.0, 1.0]",
                               "[{center_m: [5.0, 3.0, 1.5], size_m: [0.3, 6.4, 3.4], yaw_rad: 0.0, texture: none}]"));
  // Proving unreachability explores every reachable voxel: no deadline, so the test does
  // not depend on the machine's speed.
  const std::string config = write_file(dir, "c.yaml", apace::testing::kIterationBudgetsOnlyYaml);
  const RunResult r = run("--scenario " + path + " --config " + config);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("\"status\": \"unreachable\""), std::string::npos) << r.out;
  EXPECT_EQ(count_lines(r.err), 1u);
}

}  // namespace

namespace {

double json_number(const std::string& json, const std::string& key) {
  const auto at = json.find("\"" + key + "\": ");
  if (at == std::string::npos) return std::nan("");
  return std::strtod(json.c_str() + at + key.size() + 4, nullptr);
}

// One committed world per generated family (scenarios/worlds/, written by apace-worlds):
// planned ok and valid on the exact geometry, by both planners.
TEST(ApacePlan, PlansEveryCommittedFamilyWorldValidlyOnTheExactGeometry) {
  const std::string out = temp_dir("worlds");
  const std::string config = write_file(out, "config.yaml", apace::testing::kIterationBudgetsOnlyYaml);
  int worlds = 0;
  for (const auto& entry : fs::directory_iterator(std::string(APACE_SOURCE_DIR) + "/scenarios/worlds")) {
    if (entry.path().extension() != ".yaml") continue;
    ++worlds;
    for (const char* planner : {"pag", "apace"}) {
      const RunResult r = run("--scenario " + entry.path().string() + " --planner " + planner + " --config " + config +
                              " --no-plot");
      EXPECT_EQ(r.exit_code, 0) << entry.path().filename() << " " << planner << ": " << r.err;
      EXPECT_NE(r.out.find("\"valid\": true"), std::string::npos) << entry.path().filename() << " " << planner;
      EXPECT_GE(json_number(r.out, "min_clearance_exact_m"), json_number(r.out, "required_clearance_m"))
          << entry.path().filename() << " " << planner;
    }
  }
  EXPECT_EQ(worlds, 7);  // one per family
}

// A plan the planner calls ok on its map but that cuts through a box thinner than a voxel
// cannot happen (the map covers the box); the exact figure is reported beside the ESDF one.
TEST(ApacePlan, ReportsTheExactClearanceBesideTheMapOne) {
  const std::string out = temp_dir("exact");
  const std::string config = write_file(out, "config.yaml", apace::testing::kIterationBudgetsOnlyYaml);
  const RunResult r = run("--scenario " + kScenario + " --planner pag --config " + config + " --no-plot");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const double map = json_number(r.out, "min_clearance_m");
  const double exact = json_number(r.out, "min_clearance_exact_m");
  EXPECT_GT(exact, 0.3);
  EXPECT_LT(exact, map);  // the voxel map overestimates distances by up to sqrt(3) x resolution
  EXPECT_GT(exact, map - std::sqrt(3.0) * 0.1);
  EXPECT_NE(r.out.find("\"violations\": []"), std::string::npos);
}

}  // namespace

// apace-eval as a user runs it: usage errors (exit 2, one stderr line), and a small
// two-run evaluation with its JSON rows and the files written with --out (determinism of the
// runs themselves is tested in evaluation_test).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "support/run_tool.hpp"

namespace {

namespace fs = std::filesystem;
using CliRun = apace::testing::ToolResult;

std::string temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("apace_eval_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

CliRun run(const std::string& args) { return apace::testing::run_tool("apace-eval", args); }

// A 12 x 6 x 3 m room with rich walls and a rich box, a 4 m flight.
const char* kRoom =
    "version: 1\nname: small\n"
    "world: {min_m: [-6, -3, 0], max_m: [6, 3, 3], resolution_m: 0.1, walls_texture: rich}\n"
    "obstacles:\n  - {center_m: [0.0, 1.2, 1.0], size_m: [1.5, 1.2, 2.0], yaw_rad: 0.0, texture: rich}\n"
    "features: {density_per_m2: 2.0, seed: 1}\n"
    "start: {position_m: [-2.0, 0.0, 1.2], yaw_rad: 0.0}\ngoal: {position_m: [2.0, 0.0, 1.2]}\n"
    "limits: {v_max_mps: 2.0, a_max_mps2: 2.5}\n"
    "camera: {hfov_deg: 86.0, vfov_deg: 57.0, width_px: 640, height_px: 480, rate_hz: 20.0, depth_m: 5.0}\n";

TEST(ApaceEval, UsageErrorsExitTwo) {
  EXPECT_EQ(run("--help").exit_code, 0);
  const CliRun none = run("");
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_NE(none.err.find("--scenario"), std::string::npos);
  const std::string scenario = std::string(APACE_SOURCE_DIR) + "/scenarios/paper_room.yaml";
  EXPECT_EQ(run("--scenario " + scenario + " --vmax fast").exit_code, 2);
  EXPECT_EQ(run("--scenario " + scenario + " --runs 0").exit_code, 2);
  EXPECT_EQ(run("--scenario " + scenario + " --planners nope --runs 1").exit_code, 2);
  EXPECT_EQ(run("--scenario /nonexistent.yaml").exit_code, 2);
  EXPECT_EQ(run("--scenario " + scenario + " --texture-seed 1 --texture-seeds 2,3").exit_code, 2);
  EXPECT_EQ(run("--scenario " + scenario + " --texture-seeds 1,x").exit_code, 2);
  EXPECT_EQ(run("--scenario " + scenario + " --exposure-ms 60").exit_code, 2);
}

// Two texture seeds and motion blur: one plan, a row per seed, run files tagged by seed.
TEST(ApaceEval, TextureSeedsGiveOneRowEachWithBlur) {
  if (!std::string(APACE_TEST_EMULATOR).empty()) {
    // Motion blur renders blur_subframes (8) sub-frames per image, for two scene seeds: under
    // qemu-user the test took 897.5 s (31.8 s natively; load 4-6 on a 2-core VM), at the 900 s kill of the
    // emulator wrapper (APACE_EMULATOR_TIMEOUT).
    // SmallEvaluationWritesRowsTableAndCsvs still runs apace-eval emulated, and renderer_test
    // the blur itself.
    GTEST_SKIP() << "emulated: two blurred closed-loop runs took 897.5 s under qemu-user (the emulator's kill "
                    "is at 900 s); run it on the host or the target";
  }
  const std::string dir = temp_dir("seeds");
  const std::string scenario = dir + "/small.yaml";
  std::ofstream(scenario) << kRoom;
  const CliRun r = run("--scenario " + scenario + " --planners pag --runs 1 --texture-seeds 1,2 --exposure-ms 5 --no-plot --out " +
                       dir + "/out");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* key : {"\"texture_seed\": 1", "\"texture_seed\": 2", "\"exposure_ms\": 5"}) {
    EXPECT_NE(r.out.find(key), std::string::npos) << key << " in " << r.out;
  }
  EXPECT_NE(r.out.find("\"texture_seeds\": ["), std::string::npos) << r.out;
  for (const char* f : {"/out/pag_v2_plan.csv", "/out/runs/pag_v2_t1_run0.csv", "/out/runs/pag_v2_t2_run0.csv"}) {
    EXPECT_TRUE(fs::exists(dir + f)) << f;
  }
  std::ifstream md(dir + "/out/table.md");
  std::stringstream ss;
  ss << md.rdbuf();
  EXPECT_NE(ss.str().find("| 2 m/s | pag | 2 |"), std::string::npos) << ss.str();
}

TEST(ApaceEval, SmallEvaluationWritesRowsTableAndCsvs) {
  const std::string dir = temp_dir("small");
  const std::string scenario = dir + "/small.yaml";
  std::ofstream(scenario) << kRoom;
  const CliRun r = run("--scenario " + scenario + " --planners pag --runs 2 --jobs 2 --seed 5 --no-plot --out " + dir + "/out");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* key : {"\"results\"", "\"planner\": \"pag\"", "\"vmax_mps\": 2", "\"length_m\"", "\"planning_time_s\"",
                          "\"fail\": 0", "\"runs\": 2", "\"ge_avg_m\"", "\"ge_std_m\"", "\"rmse_avg_m\"", "\"rmse_std_m\"",
                          "\"wrong_inlier_share\""}) {
    EXPECT_NE(r.out.find(key), std::string::npos) << key << " in " << r.out;
  }
  EXPECT_NE(r.err.find("pag_v2 run 1"), std::string::npos);  // progress on stderr
  for (const char* f : {"/out/results.json", "/out/table.md", "/out/scene.json", "/out/pag_v2_plan.csv",
                        "/out/runs/pag_v2_run0.csv", "/out/runs/pag_v2_run1.csv"}) {
    EXPECT_TRUE(fs::exists(dir + f)) << f;
  }
  std::ifstream csv(dir + "/out/runs/pag_v2_run0.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("t_s,x_true_m,y_true_m,z_true_m,x_est_m,y_est_m,z_est_m,error_m", 0), 0u);
  std::ifstream md(dir + "/out/table.md");
  std::stringstream ss;
  ss << md.rdbuf();
  EXPECT_NE(ss.str().find("| 2 m/s | pag |"), std::string::npos) << ss.str();
}

}  // namespace

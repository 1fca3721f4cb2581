#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <string_view>

#include "apace/scenario/scenario.hpp"

namespace apace {
namespace {

namespace fs = std::filesystem;

const std::string kPaperRoom = std::string(APACE_SOURCE_DIR) + "/scenarios/paper_room.yaml";
const std::string kSource = "scenarios/bad.yaml";

// A small valid scenario; tests edit it with with().
const std::string kBase =
    "version: 1\n"
    "name: test_room\n"
    "world: {min_m: [0, 0, 0], max_m: [10, 8, 3], resolution_m: 0.1, walls_texture: none}\n"
    "obstacles:\n"
    "  - {name: a, center_m: [5, 4, 1], size_m: [2, 2, 2], yaw_rad: 0.3, texture: rich}\n"
    "  - {center_m: [2, 2, 0.5], size_m: [1, 1, 1], yaw_rad: 0.0, texture: none}\n"
    "features: {density_per_m2: 20.0, seed: 7}\n"
    "start: {position_m: [1, 1, 1], yaw_rad: 0.0}\n"
    "goal: {position_m: [9, 7, 1]}\n"
    "limits: {v_max_mps: 2.0, a_max_mps2: 2.5}\n"
    "camera: {hfov_deg: 86.0, vfov_deg: 57.0, width_px: 640, height_px: 480, rate_hz: 20.0, "
    "depth_m: 5.0}\n";

// `text` with the first occurrence of `from` replaced by `to` (which must exist).
std::string with(std::string text, std::string_view from, std::string_view to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << "test bug: '" << from << "' not in the text";
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

Result<Scenario> parse(const std::string& text, const std::string& base_dir = "") {
  return parse_scenario(text, kSource, base_dir);
}

// Expects `text` to be rejected with `code` and a message that starts with the file name and
// contains `fragment` (typically "key: what is wrong").
void expect_rejected(const std::string& text, ErrorCode code, const std::string& fragment,
                     const std::string& base_dir = "") {
  const auto r = parse(text, base_dir);
  ASSERT_FALSE(r) << "accepted, expected: " << fragment;
  EXPECT_EQ(r.error().code, code) << r.error().message;
  EXPECT_EQ(r.error().message.rfind(kSource + ": ", 0), 0u) << r.error().message;
  EXPECT_NE(r.error().message.find(fragment), std::string::npos)
      << "message: " << r.error().message << "\nexpected to contain: " << fragment;
}

// Distance from p to the surface of a box (centre, full size, yaw), computed in the box frame.
double distance_to_box_surface(const Eigen::Vector3d& center, const Eigen::Vector3d& size,
                               double yaw, const Eigen::Vector3d& p) {
  const Eigen::Vector3d d = p - center;
  const double c = std::cos(yaw), s = std::sin(yaw);
  const Eigen::Vector3d local(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
  const Eigen::Vector3d q = local.cwiseAbs() - 0.5 * size;
  if ((q.array() <= 0.0).all()) return -q.maxCoeff();  // inside or on: distance to nearest face
  return q.cwiseMax(0.0).norm();
}

bool strictly_inside(const BoxObstacle& b, const Eigen::Vector3d& p, double margin) {
  const Eigen::Vector3d d = p - b.center_m;
  const double c = std::cos(b.yaw_rad), s = std::sin(b.yaw_rad);
  const Eigen::Vector3d local(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
  return ((local.cwiseAbs() - 0.5 * b.size_m).array() < -margin).all();
}

// Distance from p to the nearest textured surface of s (walls and boxes).
double distance_to_textured(const Scenario& s, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  if (s.walls_texture != Texture::kNone) {
    best = distance_to_box_surface(0.5 * (s.world_min_m + s.world_max_m),
                                   s.world_max_m - s.world_min_m, 0.0, p);
  }
  for (const auto& b : s.obstacles) {
    if (b.texture == Texture::kNone) continue;
    best = std::min(best, distance_to_box_surface(b.center_m, b.size_m, b.yaw_rad, p));
  }
  return best;
}

void expect_features_on_textured_faces(const Scenario& s) {
  for (const auto& p : s.features) {
    ASSERT_LT(distance_to_textured(s, p), 1e-6) << p.transpose();
    EXPECT_TRUE(((p - s.world_min_m).array() >= -1e-3).all()) << p.transpose();
    EXPECT_TRUE(((s.world_max_m - p).array() >= -1e-3).all()) << p.transpose();
    int inside = 0;
    for (const auto& b : s.obstacles) inside += strictly_inside(b, p, 1e-3) ? 1 : 0;
    EXPECT_EQ(inside, 0) << "feature inside an obstacle: " << p.transpose();
  }
}

class TempDir : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("apace_scenario_test_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) const {
    const auto path = (dir_ / name).string();
    std::ofstream out(path, std::ios::binary);
    out << text;
    return path;
  }
  fs::path dir_;
};

// ---------------------------------------------------------------------------- paper_room

TEST(PaperRoom, LoadsAndMatchesThePaperScene) {
  const auto r = load_scenario(kPaperRoom);
  ASSERT_TRUE(r) << r.error().message;
  const Scenario& s = *r;
  EXPECT_EQ(s.name, "paper_room");
  EXPECT_EQ(s.source_path, kPaperRoom);
  EXPECT_EQ(s.walls_texture, Texture::kNone);
  EXPECT_DOUBLE_EQ(s.feature_density_per_m2, 20.0);
  EXPECT_EQ(s.feature_seed, 1u);
  EXPECT_DOUBLE_EQ(s.v_max_mps, 2.0);
  EXPECT_DOUBLE_EQ(s.a_max_mps2, 2.5);
  EXPECT_DOUBLE_EQ(s.camera.hfov_deg, 86.0);
  EXPECT_DOUBLE_EQ(s.camera.vfov_deg, 57.0);
  EXPECT_EQ(s.camera.width_px, 640);
  EXPECT_EQ(s.camera.height_px, 480);

  const double dist = (s.goal_position_m - s.start_position_m).norm();
  EXPECT_GE(dist, 18.0);
  EXPECT_LE(dist, 20.0);

  int rich = 0;
  const BoxObstacle* grey = nullptr;
  const BoxObstacle* red = nullptr;
  for (const auto& b : s.obstacles) {
    EXPECT_FALSE(b.name.empty());
    if (b.texture == Texture::kRich) ++rich;
    if (b.name == "grey_grid_box") grey = &b;
    if (b.name == "small_red_box") red = &b;
    // Inside the world (a yawed box by its bounding circle) and not below the floor.
    const double reach = 0.5 * std::hypot(b.size_m.x(), b.size_m.y());
    EXPECT_GE(b.center_m.x() - reach, s.world_min_m.x()) << b.name;
    EXPECT_LE(b.center_m.x() + reach, s.world_max_m.x()) << b.name;
    EXPECT_GE(b.center_m.y() - reach, s.world_min_m.y()) << b.name;
    EXPECT_LE(b.center_m.y() + reach, s.world_max_m.y()) << b.name;
    EXPECT_GE(b.center_m.z() - 0.5 * b.size_m.z(), s.world_min_m.z() - 1e-9) << b.name;
    EXPECT_LE(b.center_m.z() + 0.5 * b.size_m.z(), s.world_max_m.z()) << b.name;
    // Start and goal are free (with a margin).
    EXPECT_FALSE(strictly_inside(b, s.start_position_m, -0.5)) << b.name;
    EXPECT_FALSE(strictly_inside(b, s.goal_position_m, -0.5)) << b.name;
  }
  EXPECT_GE(rich, 4);
  ASSERT_NE(grey, nullptr);
  ASSERT_NE(red, nullptr);
  EXPECT_EQ(grey->texture, Texture::kGrid);
  EXPECT_EQ(red->texture, Texture::kRich);
  EXPECT_LE(red->size_m.maxCoeff(), 0.8);

  // The straight start->goal line is blocked (by the pile, not by the grey or red box).
  bool blocked = false;
  const Eigen::Vector3d a = s.start_position_m, b = s.goal_position_m;
  for (int i = 0; i <= 1000 && !blocked; ++i) {
    const Eigen::Vector3d p = a + (b - a) * (i / 1000.0);
    for (const auto& box : s.obstacles) {
      if (&box != grey && &box != red && strictly_inside(box, p, 0.0)) blocked = true;
    }
  }
  EXPECT_TRUE(blocked);
  // The grey box stands beside the straight line, within 2.5 m of it.
  const Eigen::Vector3d dir = (b - a).normalized();
  const Eigen::Vector3d rel = grey->center_m - a;
  EXPECT_LT((rel - rel.dot(dir) * dir).head<2>().norm(), 2.5);

  EXPECT_GT(s.features.size(), 500u);
  expect_features_on_textured_faces(s);
}

TEST(PaperRoom, LoadingTwiceGivesTheSameFeaturesBitForBit) {
  const auto a = load_scenario(kPaperRoom);
  const auto b = load_scenario(kPaperRoom);
  ASSERT_TRUE(a && b);
  ASSERT_EQ(a->features.size(), b->features.size());
  for (std::size_t i = 0; i < a->features.size(); ++i) {
    ASSERT_EQ(a->features[i], b->features[i]) << i;
  }
  EXPECT_EQ(sample_surface_features(*a), a->features);
}

// -------------------------------------------------------------------------- clean parsing

TEST(ParseScenario, ReadsEveryField) {
  const auto r = parse(kBase);
  ASSERT_TRUE(r) << r.error().message;
  const Scenario& s = *r;
  EXPECT_EQ(s.name, "test_room");
  EXPECT_EQ(s.source_path, kSource);
  EXPECT_EQ(s.world_min_m, Eigen::Vector3d(0, 0, 0));
  EXPECT_EQ(s.world_max_m, Eigen::Vector3d(10, 8, 3));
  EXPECT_DOUBLE_EQ(s.resolution_m, 0.1);
  ASSERT_EQ(s.obstacles.size(), 2u);
  EXPECT_EQ(s.obstacles[0].name, "a");
  EXPECT_EQ(s.obstacles[0].center_m, Eigen::Vector3d(5, 4, 1));
  EXPECT_EQ(s.obstacles[0].size_m, Eigen::Vector3d(2, 2, 2));
  EXPECT_DOUBLE_EQ(s.obstacles[0].yaw_rad, 0.3);
  EXPECT_EQ(s.obstacles[0].texture, Texture::kRich);
  EXPECT_EQ(s.obstacles[1].name, "");
  EXPECT_EQ(s.obstacles[1].texture, Texture::kNone);
  EXPECT_EQ(s.feature_seed, 7u);
  EXPECT_TRUE(s.features_file.empty());
  EXPECT_EQ(s.start_position_m, Eigen::Vector3d(1, 1, 1));
  EXPECT_EQ(s.goal_position_m, Eigen::Vector3d(9, 7, 1));
  EXPECT_DOUBLE_EQ(s.yaw_rate_max_radps, 1.57);  // the documented default
  EXPECT_DOUBLE_EQ(s.camera.rate_hz, 20.0);
  EXPECT_DOUBLE_EQ(s.camera.depth_m, 5.0);

  const auto explicit_rate = parse(with(kBase, "a_max_mps2: 2.5", "a_max_mps2: 2.5, yaw_rate_max_radps: 3"));
  ASSERT_TRUE(explicit_rate) << explicit_rate.error().message;
  EXPECT_DOUBLE_EQ(explicit_rate->yaw_rate_max_radps, 3.0);

  const auto no_obstacles = parse(with(kBase,
      "  - {name: a, center_m: [5, 4, 1], size_m: [2, 2, 2], yaw_rad: 0.3, texture: rich}\n"
      "  - {center_m: [2, 2, 0.5], size_m: [1, 1, 1], yaw_rad: 0.0, texture: none}\n", ""));
  EXPECT_FALSE(no_obstacles);  // "obstacles:" with nothing is null, not a list
  const auto empty_list = parse(with(kBase, "obstacles:\n  - {name: a, center_m: [5, 4, 1], size_m: [2, 2, 2], yaw_rad: 0.3, texture: rich}\n  - {center_m: [2, 2, 0.5], size_m: [1, 1, 1], yaw_rad: 0.0, texture: none}\n", "obstacles: []\n"));
  ASSERT_TRUE(empty_list) << empty_list.error().message;
  EXPECT_TRUE(empty_list->obstacles.empty());
}

TEST(TextureName, RoundTripsTheFileNames) {
  EXPECT_EQ(texture_name(Texture::kNone), "none");
  EXPECT_EQ(texture_name(Texture::kRich), "rich");
  EXPECT_EQ(texture_name(Texture::kGrid), "grid");
}

// ---------------------------------------------------------------------------- bad input

TEST(ParseScenario, RejectsUnknownKeys) {
  expect_rejected(kBase + "colour: red\n", ErrorCode::kParseError,
                  "scenarios/bad.yaml: unknown key 'colour'");
  expect_rejected(with(kBase, "a_max_mps2: 2.5}", "a_max_mps2: 2.5, jerk_max: 3}"),
                  ErrorCode::kParseError, "scenarios/bad.yaml: limits: unknown key 'jerk_max'");
  expect_rejected(with(kBase, "v_max_mps: 2.0, a_max_mps2: 2.5", "v_max_mps: 2.0, v_mx_mps: 2.0, a_max_mps2: 2.5"),
                  ErrorCode::kParseError, "limits: unknown key 'v_mx_mps'");
  expect_rejected(with(kBase, "0.0, texture: none}", "0.0, texture: none, color: red}"),
                  ErrorCode::kParseError, "obstacles[1]: unknown key 'color'");
  expect_rejected(with(kBase, "seed: 7}", "seed: 7, fil: x.csv}"), ErrorCode::kParseError,
                  "features: unknown key 'fil'");
}

TEST(ParseScenario, RejectsMissingRequiredKeys) {
  expect_rejected(with(kBase, "start: {position_m: [1, 1, 1], yaw_rad: 0.0}",
                       "start: {yaw_rad: 0.0}"),
                  ErrorCode::kParseError, "scenarios/bad.yaml: start.position_m: missing required key");
  expect_rejected(with(kBase, ", yaw_rad: 0.0}\ngoal", "}\ngoal"), ErrorCode::kParseError,
                  "start.yaw_rad: missing required key");
  expect_rejected(with(kBase, "name: test_room\n", ""), ErrorCode::kParseError,
                  "name: missing required key");
  expect_rejected(with(kBase, "goal: {position_m: [9, 7, 1]}\n", ""), ErrorCode::kParseError,
                  "goal: missing required key");
  expect_rejected(with(kBase, ", texture: rich}", "}"), ErrorCode::kParseError,
                  "obstacles[0].texture: missing required key");
}

TEST(ParseScenario, RejectsWrongTypes) {
  expect_rejected(with(kBase, "resolution_m: 0.1", "resolution_m: fine"), ErrorCode::kParseError,
                  "world.resolution_m: must be a number, got 'fine'");
  expect_rejected(with(kBase, "v_max_mps: 2.0", "v_max_mps: \"2.0\""), ErrorCode::kParseError,
                  "limits.v_max_mps: must be a number");
  expect_rejected(with(kBase, "width_px: 640", "width_px: 640.5"), ErrorCode::kInvalidArgument,
                  "camera.width_px: must be an integer");
  expect_rejected(with(kBase, "seed: 7", "seed: lucky"), ErrorCode::kParseError,
                  "features.seed: must be an integer, got 'lucky'");
  expect_rejected(with(kBase, "name: test_room", "name: [a, b]"), ErrorCode::kParseError,
                  "name: must be a string");
  expect_rejected(with(kBase, "camera: {", "camera: 5\nnot_camera: {"), ErrorCode::kParseError,
                  "camera: must be a mapping, got '5'");
  expect_rejected(with(kBase, "obstacles:\n", "obstacles: {}\nx:\n"), ErrorCode::kParseError,
                  "obstacles: must be a list of boxes");
}

TEST(ParseScenario, RejectsAListOfTwoForAVec3) {
  expect_rejected(with(kBase, "position_m: [1, 1, 1]", "position_m: [1, 1]"),
                  ErrorCode::kInvalidArgument,
                  "scenarios/bad.yaml: start.position_m: must be a list of 3 numbers, got a list of 2");
  expect_rejected(with(kBase, "size_m: [2, 2, 2]", "size_m: [2, 2, 2, 2]"),
                  ErrorCode::kInvalidArgument,
                  "obstacles[0].size_m: must be a list of 3 numbers, got a list of 4");
  expect_rejected(with(kBase, "min_m: [0, 0, 0]", "min_m: 0"), ErrorCode::kParseError,
                  "world.min_m: must be a list of 3 numbers, got '0'");
}

TEST(ParseScenario, RejectsNanAndInf) {
  expect_rejected(with(kBase, "v_max_mps: 2.0", "v_max_mps: .nan"), ErrorCode::kInvalidArgument,
                  "limits.v_max_mps: must be a finite number in (0, 20], got .nan");
  expect_rejected(with(kBase, "goal: {position_m: [9, 7, 1]}", "goal: {position_m: [9, 7, .inf]}"),
                  ErrorCode::kInvalidArgument, "goal.position_m[2]: must be a finite number");
  expect_rejected(with(kBase, "yaw_rad: 0.3", "yaw_rad: -.inf"), ErrorCode::kInvalidArgument,
                  "obstacles[0].yaw_rad: must be a finite number, got -.inf");
  expect_rejected(with(kBase, "density_per_m2: 20.0", "density_per_m2: .NaN"),
                  ErrorCode::kInvalidArgument, "features.density_per_m2: must be a finite number");
}

TEST(ParseScenario, RejectsOutOfRange) {
  const auto r = parse(with(kBase, "resolution_m: 0.1", "resolution_m: 5"));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(r.error().message, "scenarios/bad.yaml: world.resolution_m: must be in [0.02, 1], got 5");

  expect_rejected(with(kBase, "v_max_mps: 2.0", "v_max_mps: 0"), ErrorCode::kInvalidArgument,
                  "limits.v_max_mps: must be in (0, 20], got 0");
  expect_rejected(with(kBase, "a_max_mps2: 2.5", "a_max_mps2: 31"), ErrorCode::kInvalidArgument,
                  "limits.a_max_mps2: must be in (0, 30], got 31");
  expect_rejected(with(kBase, "a_max_mps2: 2.5", "a_max_mps2: 2.5, yaw_rate_max_radps: 11"),
                  ErrorCode::kInvalidArgument, "limits.yaw_rate_max_radps: must be in (0, 10], got 11");
  expect_rejected(with(kBase, "hfov_deg: 86.0", "hfov_deg: 179"), ErrorCode::kInvalidArgument,
                  "camera.hfov_deg: must be in (1, 179), got 179");
  expect_rejected(with(kBase, "height_px: 480", "height_px: 8"), ErrorCode::kInvalidArgument,
                  "camera.height_px: must be in [16, 8192], got 8");
  expect_rejected(with(kBase, "rate_hz: 20.0", "rate_hz: 2000"), ErrorCode::kInvalidArgument,
                  "camera.rate_hz: must be in (0, 1000], got 2000");
  expect_rejected(with(kBase, "depth_m: 5.0", "depth_m: 0"), ErrorCode::kInvalidArgument,
                  "camera.depth_m: must be in (0, 100], got 0");
  expect_rejected(with(kBase, "density_per_m2: 20.0", "density_per_m2: 1001"),
                  ErrorCode::kInvalidArgument, "features.density_per_m2: must be in [0, 1000], got 1001");
  expect_rejected(with(kBase, "seed: 7", "seed: -1"), ErrorCode::kInvalidArgument,
                  "features.seed: must be in [0, ");
  expect_rejected(with(kBase, "size_m: [2, 2, 2]", "size_m: [2, 0, 2]"), ErrorCode::kInvalidArgument,
                  "obstacles[0].size_m[1]: must be in (0, 1000], got 0");
  expect_rejected(with(kBase, "max_m: [10, 8, 3]", "max_m: [10, 0, 3]"), ErrorCode::kInvalidArgument,
                  "world.max_m: must be greater than world.min_m on every axis, got extent [10, 0, 3]");
  expect_rejected(with(kBase, "max_m: [10, 8, 3]", "max_m: [250, 8, 3]"), ErrorCode::kInvalidArgument,
                  "world.max_m: the world may extend at most 200 m per axis");
}

TEST(ParseScenario, RejectsBadTextureName) {
  const auto r = parse(with(kBase, "0.0, texture: none}", "0.0, texture: wood}"));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(r.error().message,
            "scenarios/bad.yaml: obstacles[1].texture: must be one of none|rich|grid, got 'wood'");
  expect_rejected(with(kBase, "walls_texture: none", "walls_texture: brick"),
                  ErrorCode::kInvalidArgument, "world.walls_texture: must be one of none|rich|grid, got 'brick'");
}

TEST(ParseScenario, RejectsOtherVersions) {
  expect_rejected(with(kBase, "version: 1", "version: 2"), ErrorCode::kInvalidArgument,
                  "scenarios/bad.yaml: version: must be 1");
  // A newer file reports its version before any of its new keys.
  expect_rejected(with(kBase, "version: 1", "version: 2\nnew_section: {a: 1}"),
                  ErrorCode::kInvalidArgument, "version: must be 1");
  expect_rejected(with(kBase, "version: 1\n", ""), ErrorCode::kParseError,
                  "version: missing required key");
}

TEST(ParseScenario, RejectsMalformedYaml) {
  expect_rejected(with(kBase, "resolution_m: 0.1, walls_texture: none}", "resolution_m: 0.1, walls_texture: none"),
                  ErrorCode::kParseError, "scenarios/bad.yaml: YAML syntax error at line ");
  expect_rejected("version: 1\nname: [a\n", ErrorCode::kParseError, "YAML syntax error at line ");
  expect_rejected(kBase + "name: again\n", ErrorCode::kParseError, "duplicate key 'name'");
}

TEST(ParseScenario, RejectsAnEmptyFile) {
  expect_rejected("", ErrorCode::kParseError, "scenarios/bad.yaml: the file is empty");
  expect_rejected("# nothing but a comment\n", ErrorCode::kParseError, "the file is empty");
  expect_rejected("just a string\n", ErrorCode::kParseError, "scenarios/bad.yaml: must be a mapping");
}

TEST(LoadScenario, RejectsANonexistentFile) {
  const std::string path = "/nonexistent/apace/none.yaml";
  const auto r = load_scenario(path);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kIoError);
  EXPECT_EQ(r.error().message.rfind(path + ": cannot read file", 0), 0u) << r.error().message;
}

TEST(ParseScenario, RejectsADensityThatWouldExhaustMemory) {
  const auto big = with(with(kBase, "max_m: [10, 8, 3]", "max_m: [200, 200, 200]"),
                        "walls_texture: none", "walls_texture: rich");
  expect_rejected(with(big, "density_per_m2: 20.0", "density_per_m2: 1000"),
                  ErrorCode::kCapacityExceeded, "features.density_per_m2: would sample");
}

// ------------------------------------------------------------------------- features.file

using FeaturesFile = TempDir;

TEST_F(FeaturesFile, ReplacesSamplingAndResolvesAgainstTheScenarioFolder) {
  write("pts.csv", "x_m,y_m,z_m\n1,2,3\n\n# a comment\n 4.5 , -1e-1 ,+6\r\n");
  const auto text = with(kBase, "seed: 7}", "seed: 7, file: pts.csv}");
  const auto r = parse(text, dir_.string());
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->features.size(), 2u);
  EXPECT_EQ(r->features[0], Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(r->features[1], Eigen::Vector3d(4.5, -0.1, 6));
  EXPECT_EQ(fs::path(r->features_file), dir_ / "pts.csv");

  // The header is optional; load_scenario resolves against the YAML file's folder.
  write("plain.csv", "7,8,9\n");
  const auto path = write("room.yaml", with(kBase, "seed: 7}", "seed: 7, file: plain.csv}"));
  const auto loaded = load_scenario(path);
  ASSERT_TRUE(loaded) << loaded.error().message;
  ASSERT_EQ(loaded->features.size(), 1u);
  EXPECT_EQ(loaded->features[0], Eigen::Vector3d(7, 8, 9));
}

TEST_F(FeaturesFile, MissingFileIsAnErrorNamingIt) {
  const auto text = with(kBase, "seed: 7}", "seed: 7, file: nope.csv}");
  expect_rejected(text, ErrorCode::kIoError, "features.file: cannot read '" + (dir_ / "nope.csv").string() + "'",
                  dir_.string());
}

TEST_F(FeaturesFile, MalformedLineIsAnErrorNamingFileAndLine) {
  const auto text = with(kBase, "seed: 7}", "seed: 7, file: pts.csv}");
  const std::string csv = (dir_ / "pts.csv").string();
  write("pts.csv", "x_m,y_m,z_m\n1,2,3\n1,2\n");
  expect_rejected(text, ErrorCode::kParseError, "features.file: " + csv + ":3: expected 3 finite numbers", dir_.string());
  write("pts.csv", "1,2,3\n1,2,3,4\n");
  expect_rejected(text, ErrorCode::kParseError, csv + ":2:", dir_.string());
  write("pts.csv", "1,2,3\n1,nan,3\n");
  expect_rejected(text, ErrorCode::kParseError, csv + ":2:", dir_.string());
  write("pts.csv", "1,2,3\nx_m,y_m,z_m\n");  // a header only on the first line
  expect_rejected(text, ErrorCode::kParseError, csv + ":2:", dir_.string());
  write("pts.csv", "a,b,c\n");
  expect_rejected(text, ErrorCode::kParseError, csv + ":1: expected 3 finite numbers x_m,y_m,z_m, got 'a,b,c'",
                  dir_.string());
  expect_rejected(with(kBase, "seed: 7}", "seed: 7, file: ''}"), ErrorCode::kInvalidArgument,
                  "features.file: must name a CSV file");
}

// ----------------------------------------------------------------------------- sampling

// A world with rich walls and boxes of every kind (yawed, untextured, overlapping, poking out).
const std::string kTextured = with(with(kBase, "walls_texture: none", "walls_texture: rich"),
    "  - {center_m: [2, 2, 0.5], size_m: [1, 1, 1], yaw_rad: 0.0, texture: none}\n",
    "  - {center_m: [2, 2, 0.5], size_m: [1, 1, 1], yaw_rad: 0.0, texture: none}\n"
    "  - {center_m: [2.4, 2.3, 0.9], size_m: [1, 1.2, 0.8], yaw_rad: -0.7, texture: grid}\n"
    "  - {center_m: [9.8, 7, 1.5], size_m: [1, 1, 1], yaw_rad: 0.2, texture: rich}\n");

TEST(SampleSurfaceFeatures, PointsLieOnTexturedFacesOnly) {
  const auto r = parse(kTextured);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_GT(r->features.size(), 1000u);
  expect_features_on_textured_faces(*r);
  // Nothing is sampled on the untextured box (its faces are not textured; points of other
  // surfaces that touch it stay). No point lies on its faces far from any textured surface.
  const auto& plain = r->obstacles[1];
  for (const auto& p : r->features) {
    const double d = distance_to_box_surface(plain.center_m, plain.size_m, plain.yaw_rad, p);
    if (d < 1e-9) {
      EXPECT_LT(distance_to_textured(*r, p), 1e-6);
    }
  }
}

TEST(SampleSurfaceFeatures, IsDeterministicAndSeeded) {
  const auto a = parse(kTextured);
  const auto b = parse(kTextured);
  const auto c = parse(with(kTextured, "seed: 7", "seed: 8"));
  ASSERT_TRUE(a && b && c);
  EXPECT_EQ(a->features, b->features);
  EXPECT_EQ(sample_surface_features(*a), a->features);
  EXPECT_NE(a->features, c->features);
}

TEST(SampleSurfaceFeatures, AllTexturesNoneGivesNoFeatures) {
  const auto r = parse(with(kBase, "texture: rich", "texture: none"));
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_TRUE(r->features.empty());
  const auto zero = parse(with(kTextured, "density_per_m2: 20.0", "density_per_m2: 0"));
  ASSERT_TRUE(zero) << zero.error().message;
  EXPECT_TRUE(zero->features.empty());
}

TEST(SampleSurfaceFeatures, CountIsRoundOfAreaTimesDensityPerFace) {
  // One free-floating yawed box: nothing is dropped, so the count is exact.
  const auto r = parse(with(with(kBase, "size_m: [2, 2, 2]", "size_m: [1.5, 2, 1.25]"),
                            "density_per_m2: 20.0", "density_per_m2: 13"));
  ASSERT_TRUE(r) << r.error().message;
  const double x = 1.5, y = 2.0, z = 1.25, d = 13.0;
  const double expected = 2 * std::round(y * z * d) + 2 * std::round(x * z * d) + 2 * std::round(x * y * d);
  EXPECT_EQ(static_cast<double>(r->features.size()), expected);
}

TEST(SampleSurfaceFeatures, CountScalesLinearlyWithDensity) {
  const auto low = parse(with(kTextured, "density_per_m2: 20.0", "density_per_m2: 10"));
  const auto high = parse(with(kTextured, "density_per_m2: 20.0", "density_per_m2: 40"));
  ASSERT_TRUE(low && high);
  const double ratio = static_cast<double>(high->features.size()) / static_cast<double>(low->features.size());
  EXPECT_NEAR(ratio, 4.0, 0.1);
}

TEST(SampleSurfaceFeatures, DropsPointsInsideObstaclesAndOutsideTheWorld) {
  Scenario s;
  s.world_min_m = Eigen::Vector3d(0, 0, 0);
  s.world_max_m = Eigen::Vector3d(4, 4, 4);
  s.feature_density_per_m2 = 50;
  s.feature_seed = 3;
  BoxObstacle poking;  // half of it outside the world at x > 4
  poking.center_m = Eigen::Vector3d(4, 2, 2);
  poking.size_m = Eigen::Vector3d(2, 2, 2);
  poking.texture = Texture::kRich;
  BoxObstacle inner;  // fully inside `poking`: every one of its points is dropped
  inner.center_m = Eigen::Vector3d(4, 2, 2);
  inner.size_m = Eigen::Vector3d(1, 1, 1);
  inner.texture = Texture::kGrid;
  s.obstacles = {poking, inner};
  const auto pts = sample_surface_features(s);
  ASSERT_FALSE(pts.empty());
  for (const auto& p : pts) {
    EXPECT_LE(p.x(), 4.0 + 1e-3);
    EXPECT_LT(distance_to_box_surface(poking.center_m, poking.size_m, 0.0, p), 1e-9);
  }
  // Of poking's faces only -x (full) and the inner halves of ±y, ±z remain: 4 m² + 4 * 2 m².
  EXPECT_NEAR(static_cast<double>(pts.size()), 12.0 * 50.0, 100.0);
}

}  // namespace
}  // namespace apace

namespace apace {
namespace {

TEST(ParseScenario, ReadsAnOptionalMidFlightStartAndChecksItsRange) {
  const std::string moving = with(kBase, "start: {position_m: [1, 1, 1], yaw_rad: 0.0}",
                                  "start: {position_m: [1, 1, 1], yaw_rad: 0.0, velocity_mps: [1.5, -0.5, 0.1], "
                                  "acceleration_mps2: [0.2, 0, -0.1]}");
  const auto s = parse(moving);
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(s->start_velocity_mps, Eigen::Vector3d(1.5, -0.5, 0.1));
  EXPECT_EQ(s->start_acceleration_mps2, Eigen::Vector3d(0.2, 0.0, -0.1));
  const auto at_rest = parse(kBase);
  ASSERT_TRUE(at_rest);
  EXPECT_TRUE(at_rest->start_velocity_mps.isZero(0.0));
  expect_rejected(with(moving, "velocity_mps: [1.5, -0.5, 0.1]", "velocity_mps: [45, 0, 0]"),
                  ErrorCode::kInvalidArgument, "start.velocity_mps");
  expect_rejected(with(moving, "acceleration_mps2: [0.2, 0, -0.1]", "acceleration_mps2: [0.2, .nan, 0]"),
                  ErrorCode::kInvalidArgument, "start.acceleration_mps2");
  expect_rejected(with(moving, "velocity_mps", "velocty_mps"), ErrorCode::kParseError,
                  "start: unknown key 'velocty_mps'");
}

}  // namespace
}  // namespace apace

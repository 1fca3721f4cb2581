// rt/ messages: idlc-generated types are fixed size and named after ROS 2 conventions; the
// receiver checks reject wrong versions, non-finite values and out-of-range counts; the
// RouDi mempools hold every message; every type has its ROS 2 .msg twin.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <regex>
#include <sstream>

#include "apace/rt/messages.hpp"

namespace apace::rt {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

template <class T>
void expect_named(const char* type_name) {
  const dds_topic_descriptor_t* d = MessageTraits<T>::descriptor();
  EXPECT_STREQ(d->m_typename, type_name);
  EXPECT_TRUE(d->m_flagset & DDS_TOPIC_FIXED_SIZE) << type_name << " must be fixed size for shared memory";
  EXPECT_EQ(std::string(MessageTraits<T>::kTopic).rfind("rt/apace/", 0), 0u) << MessageTraits<T>::kTopic;
  EXPECT_EQ(d->m_size, sizeof(T));
}

TEST(RtMessages, FixedSizeRos2Names) {
  expect_named<msg::CameraFrames>("apace_msgs::msg::dds_::CameraFrames_");
  expect_named<msg::Features>("apace_msgs::msg::dds_::Features_");
  expect_named<msg::Odometry>("apace_msgs::msg::dds_::Odometry_");
  expect_named<msg::Landmarks>("apace_msgs::msg::dds_::Landmarks_");
  expect_named<msg::Imu>("apace_msgs::msg::dds_::Imu_");
  expect_named<msg::Goal>("apace_msgs::msg::dds_::Goal_");
  expect_named<msg::Trajectory>("apace_msgs::msg::dds_::Trajectory_");
  expect_named<msg::PlannerStatus>("apace_msgs::msg::dds_::PlannerStatus_");
  expect_named<msg::Setpoint>("apace_msgs::msg::dds_::Setpoint_");
  expect_named<msg::LoopStatus>("apace_msgs::msg::dds_::LoopStatus_");
  expect_named<msg::AutopilotStatus>("apace_msgs::msg::dds_::AutopilotStatus_");
  expect_named<msg::FlightState>("apace_msgs::msg::dds_::FlightState_");
  expect_named<msg::Clock>("apace_msgs::msg::dds_::Clock_");
  expect_named<msg::ClockAck>("apace_msgs::msg::dds_::ClockAck_");
  EXPECT_EQ(std::string(kGroundTruthTopic).rfind("rt/apace/", 0), 0u);
}

TEST(RtMessages, ArraySizesMatchConstants) {
  msg::CameraFrames f{};
  EXPECT_EQ(sizeof f.left, std::size_t{msg::kImageWidthPx} * msg::kImageHeightPx);
  EXPECT_EQ(sizeof f.right, sizeof f.left);
  msg::Features ft{};
  EXPECT_EQ(sizeof ft.features / sizeof ft.features[0], msg::kMaxFeatures);
  msg::Landmarks lm{};
  EXPECT_EQ(sizeof lm.landmarks / sizeof lm.landmarks[0], msg::kMaxLandmarks);
  msg::Imu imu{};
  EXPECT_EQ(sizeof imu.samples / sizeof imu.samples[0], msg::kMaxImuSamples);
  msg::Trajectory t{};
  EXPECT_EQ(sizeof t.position_m / sizeof(double), 3u * msg::kMaxControlPoints);
  EXPECT_EQ(sizeof t.yaw_rad / sizeof(double), msg::kMaxControlPoints);
  msg::LoopStatus s{};
  EXPECT_EQ(sizeof s.lateness_hist / sizeof s.lateness_hist[0], msg::kHistogramBuckets);
}

msg::Odometry good_odometry() {
  msg::Odometry o{};
  stamp(o.header, msg::kFrameMapEnu, 1, 100);
  o.orientation_xyzw[3] = 1.0;
  return o;
}

msg::Trajectory good_trajectory() {
  msg::Trajectory t{};
  stamp(t.header, msg::kFrameMapEnu, 1, 100);
  t.knot_span_s = 0.2;
  t.num_position_points = 6;
  t.num_yaw_points = 6;
  return t;
}

TEST(RtMessages, ChecksRejectVersionNaNAndRange) {
  msg::Odometry o = good_odometry();
  EXPECT_EQ(check(o), Rejection::kNone);
  o.header.version = msg::kVersion + 1;
  EXPECT_EQ(check(o), Rejection::kVersion);
  o = good_odometry();
  o.velocity_mps[1] = kNaN;
  EXPECT_EQ(check(o), Rejection::kNonFinite);
  o = good_odometry();
  o.pose_covariance[35] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(check(o), Rejection::kNonFinite);
  o = good_odometry();
  o.orientation_xyzw[3] = 0.5;  // not a unit quaternion
  EXPECT_EQ(check(o), Rejection::kRange);

  msg::Trajectory t = good_trajectory();
  EXPECT_EQ(check(t), Rejection::kNone);
  t.position_m[3 * 5 + 2] = kNaN;  // last valid control point
  EXPECT_EQ(check(t), Rejection::kNonFinite);
  t = good_trajectory();
  t.position_m[3 * 6] = kNaN;  // beyond num_position_points: not part of the trajectory
  EXPECT_EQ(check(t), Rejection::kNone);
  t.num_position_points = msg::kMaxControlPoints + 1;
  EXPECT_EQ(check(t), Rejection::kRange);
  t = good_trajectory();
  t.num_position_points = 3;
  EXPECT_EQ(check(t), Rejection::kRange);
  t = good_trajectory();
  t.knot_span_s = 0.0;
  EXPECT_EQ(check(t), Rejection::kRange);
  t = good_trajectory();
  t.num_yaw_points = 5;
  EXPECT_EQ(check(t), Rejection::kRange);

  msg::Goal g{};
  stamp(g.header, msg::kFrameMapEnu, 1, 1);
  EXPECT_EQ(check(g), Rejection::kNone);
  g.command = 7;
  EXPECT_EQ(check(g), Rejection::kRange);
  g.command = 0;
  g.position_m[0] = kNaN;
  EXPECT_EQ(check(g), Rejection::kNonFinite);

  msg::Setpoint s{};
  stamp(s.header, msg::kFrameMapEnu, 1, 1);
  EXPECT_EQ(check(s), Rejection::kNone);
  s.mode = static_cast<std::uint8_t>(msg::SetpointMode::kRejoining);
  EXPECT_EQ(check(s), Rejection::kNone);
  s.mode = 4;
  EXPECT_EQ(check(s), Rejection::kRange);
  s.mode = 0;
  s.yaw_rate_radps = kNaN;
  EXPECT_EQ(check(s), Rejection::kNonFinite);

  msg::Features f{};
  stamp(f.header, msg::kFrameCameraLeft, 1, 1);
  f.count = msg::kMaxFeatures + 1;
  EXPECT_EQ(check(f), Rejection::kRange);

  msg::Landmarks lm{};
  stamp(lm.header, msg::kFrameMapEnu, 1, 1);
  lm.batches = 1;
  lm.count = 2;
  EXPECT_EQ(check(lm), Rejection::kNone);
  lm.landmarks[1].position_m[2] = kNaN;
  EXPECT_EQ(check(lm), Rejection::kNonFinite);
  lm.landmarks[1].position_m[2] = 0.0;
  lm.landmarks[0].depth_sigma_m = -1.0f;
  EXPECT_EQ(check(lm), Rejection::kRange);
  lm.landmarks[0].depth_sigma_m = 0.1f;
  lm.batch = 1;  // batch index beyond the set
  EXPECT_EQ(check(lm), Rejection::kRange);
  lm.batch = 0;
  lm.count = msg::kMaxLandmarks + 1;
  EXPECT_EQ(check(lm), Rejection::kRange);

  msg::Imu imu{};
  stamp(imu.header, msg::kFrameBodyFlu, 1, 3);
  imu.count = 2;
  imu.samples[0].stamp_ns = 2, imu.samples[1].stamp_ns = 3;
  EXPECT_EQ(check(imu), Rejection::kNone);
  imu.samples[1].linear_acceleration_mps2[1] = kNaN;
  EXPECT_EQ(check(imu), Rejection::kNonFinite);
  imu.samples[1].linear_acceleration_mps2[1] = 0.0;
  imu.samples[1].stamp_ns = 2;  // not after the previous sample
  EXPECT_EQ(check(imu), Rejection::kRange);
  imu.samples[1].stamp_ns = 3;
  imu.header.frame = msg::kFrameMapEnu;  // the body's rates only
  EXPECT_EQ(check(imu), Rejection::kRange);
  imu.header.frame = msg::kFrameBodyFlu;
  imu.samples[1].angular_velocity_radps[2] = -41.0;  // beyond any gyro's range
  EXPECT_EQ(check(imu), Rejection::kRange);
  imu.samples[1].angular_velocity_radps[2] = -39.0;
  imu.samples[0].linear_acceleration_mps2[0] = 321.0;  // beyond 32 g
  EXPECT_EQ(check(imu), Rejection::kRange);
  imu.samples[0].linear_acceleration_mps2[0] = 0.0;
  EXPECT_EQ(check(imu), Rejection::kNone);
  imu.samples[0].stamp_ns = 0;
  EXPECT_EQ(check(imu), Rejection::kRange);
  imu.samples[0].stamp_ns = 2;
  imu.count = msg::kMaxImuSamples + 1;
  EXPECT_EQ(check(imu), Rejection::kRange);

  msg::FlightState fs{};
  stamp(fs.header, msg::kFrameMapEnu, 1, 1);
  fs.state = 5;
  EXPECT_EQ(check(fs), Rejection::kNone);
  fs.state = 6;
  EXPECT_EQ(check(fs), Rejection::kRange);
  fs.state = 0;
  fs.header.version = static_cast<std::uint16_t>(msg::kVersion + 1);
  EXPECT_EQ(check(fs), Rejection::kVersion);
  EXPECT_EQ(rejection_name(Rejection::kVersion), "wrong_version");
}

// Every message fits one of RouDi's mempools with the chunk-header allowance.
TEST(RtMessages, RoudiMempoolsHoldEveryMessage) {
  std::ifstream f(std::string(APACE_SOURCE_DIR) + "/config/roudi.toml");
  ASSERT_TRUE(f) << "config/roudi.toml";
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string text = ss.str();
  std::vector<std::size_t> pools;
  const std::regex size_re(R"(^size\s*=\s*(\d+))", std::regex::multiline);
  for (auto it = std::sregex_iterator(text.begin(), text.end(), size_re); it != std::sregex_iterator(); ++it)
    pools.push_back(std::stoul((*it)[1]));
  ASSERT_FALSE(pools.empty());
  constexpr std::size_t kHeaderAllowance = 256;
  for (std::size_t p : pools) EXPECT_EQ(p % 64, 0u) << p;
  for (std::size_t size : {sizeof(msg::CameraFrames), sizeof(msg::Features), sizeof(msg::Odometry), sizeof(msg::Landmarks), sizeof(msg::Imu), sizeof(msg::Goal),
                           sizeof(msg::Trajectory), sizeof(msg::PlannerStatus), sizeof(msg::Setpoint),
                           sizeof(msg::LoopStatus), sizeof(msg::AutopilotStatus), sizeof(msg::FlightState),
                           sizeof(msg::Clock), sizeof(msg::ClockAck)}) {
    bool fits = false;
    for (std::size_t p : pools) fits = fits || p >= size + kHeaderAllowance;
    EXPECT_TRUE(fits) << "no mempool holds a " << size << "-byte message";
  }
}

std::string read_text(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// "name[size]" for every field of IDL struct `type_` (size 0 for scalars), in order.
std::vector<std::string> idl_fields(const std::string& idl, const std::string& type) {
  std::vector<std::string> out;
  const auto start = idl.find("struct " + type + "_ {");
  if (start == std::string::npos) return out;
  const auto end = idl.find("\n      };", start);
  std::stringstream body(idl.substr(start, end - start));
  std::string line;
  std::getline(body, line);  // the struct line
  const std::regex field_re(R"(^\s*[\w ]+?\s+(\w+)(?:\[(\d+)\])?;)");
  std::smatch m;
  while (std::getline(body, line))
    if (std::regex_search(line, m, field_re)) out.push_back(m[1].str() + "[" + (m[2].matched ? m[2].str() : "0") + "]");
  return out;
}

// The same for a ROS 2 .msg (constants and comments skipped).
std::vector<std::string> msg_fields(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream body(text);
  std::string line;
  const std::regex field_re(R"(^[\w/]+(?:\[(\d+)\])?\s+(\w+)\s*(?:#.*)?$)");
  std::smatch m;
  while (std::getline(body, line))
    if (std::regex_match(line, m, field_re)) out.push_back(m[2].str() + "[" + (m[1].matched ? m[1].str() : "0") + "]");
  return out;
}

// The ROS 2 .msg twins exist for every type and list the IDL's fields, in order, with the
// same array sizes.
TEST(RtMessages, Ros2MsgFilesMatchIdl) {
  const std::filesystem::path src(APACE_SOURCE_DIR);
  const std::string idl = read_text(src / "rt/msg/apace_msgs.idl");
  for (const char* name : {"Header", "CameraFrames", "Feature", "Features", "Odometry", "Landmark", "Landmarks", "ImuSample", "Imu", "Goal", "Trajectory",
                           "PlannerStatus", "Setpoint", "LoopStatus", "AutopilotStatus", "FlightState", "Clock",
                           "ClockAck"}) {
    const auto path = src / "rt/msg/ros2" / (std::string(name) + ".msg");
    ASSERT_TRUE(std::filesystem::exists(path)) << path;
    const auto want = idl_fields(idl, name);
    ASSERT_FALSE(want.empty()) << name;
    EXPECT_EQ(msg_fields(read_text(path)), want) << name;
  }
  EXPECT_NE(read_text(src / "rt/msg/ros2/Header.msg").find("uint16 MSG_VERSION=2"), std::string::npos);
}

}  // namespace
}  // namespace apace::rt

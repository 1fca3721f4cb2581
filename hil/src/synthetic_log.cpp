#include "apace/hil/synthetic_log.hpp"

#include <cmath>

#include "apace/hil/log_topics.hpp"
#include "apace/hil/mcap_writer.hpp"
#include "apace/rt/messages.hpp"
#include "apace/scenario/scenario.hpp"

namespace apace::hil {
namespace {
constexpr std::uint64_t kLogStartNs = 1'800'000'000'000'000'000ull;  // log (receive) time of t = 0, CLOCK_REALTIME-like
constexpr std::uint64_t kStampStartNs = 1'000'000'000ull;            // Header_.stamp_ns of t = 0

struct Channel {
  const LogTopic* topic = nullptr;
  std::uint16_t id = 0;
};
Result<Channel> add(mcap::McapWriter& w, const char* name) {
  const LogTopic* t = find_log_topic(name);
  if (!t) return make_error(ErrorCode::kNotConfigured, std::string("no log topic ") + name);
  auto schema = w.add_schema(t->schema_name(), "ros2msg", std::string(ros2_schema_text(*t)));
  if (!schema) return Unexpected<Error>{schema.error()};
  auto channel = w.add_channel(*schema, std::string(t->topic), "cdr",
                               {{"dds_type", t->descriptor->m_typename}, {"qos_profile", std::string(rt::qos_name(t->qos))}});
  if (!channel) return Unexpected<Error>{channel.error()};
  return Channel{t, *channel};
}
}  // namespace

Result<SyntheticLogReport> write_synthetic_log(const SyntheticLogOptions& o) {
  if (!(o.duration_s > 0 && o.duration_s <= 600) || !(o.odometry_rate_hz >= 1 && o.odometry_rate_hz <= 1000) ||
      !(o.speed_mps >= 0 && o.speed_mps <= 10) || !(o.goal_time_s >= 0) || !(o.move_time_s >= 0))
    return make_error(ErrorCode::kInvalidArgument, "synthetic log: duration (0, 600] s, rate [1, 1000] Hz, speed [0, 10] m/s");
  auto scenario = load_scenario(o.scenario_path);
  if (!scenario) return Unexpected<Error>{scenario.error()};
  mcap::WriterOptions wo;
  wo.compression = o.compression;
  auto writer = mcap::McapWriter::open(o.out_path, wo);
  if (!writer) return Unexpected<Error>{writer.error()};
  auto odom_ch = add(*writer, rt::MessageTraits<rt::msg::Odometry>::kTopic);
  if (!odom_ch) return Unexpected<Error>{odom_ch.error()};
  auto goal_ch = add(*writer, rt::MessageTraits<rt::msg::Goal>::kTopic);
  if (!goal_ch) return Unexpected<Error>{goal_ch.error()};

  CdrWriter cdr;
  SyntheticLogReport report;
  std::uint32_t sequence = 0;
  auto put = [&](const Channel& c, const void* sample, double t_s) -> Status {
    const auto bytes = cdr.serialize(*c.topic, sample);
    mcap::MessageView m;
    m.channel_id = c.id;
    m.sequence = ++sequence;
    m.log_time_ns = m.publish_time_ns = kLogStartNs + static_cast<std::uint64_t>(std::llround(t_s * 1e9));
    m.data = bytes.data();
    m.size = bytes.size();
    ++report.messages;
    return writer->write(m);
  };

  const Eigen::Vector3d start = scenario->start_position_m;
  const double yaw = scenario->start_yaw_rad;
  const Eigen::Vector3d dir(std::cos(yaw), std::sin(yaw), 0.0);
  const auto n = static_cast<std::uint64_t>(std::floor(o.duration_s * o.odometry_rate_hz));
  bool goal_sent = false;
  std::uint64_t odom_seq = 0;
  for (std::uint64_t i = 0; i <= n; ++i) {
    const double t = static_cast<double>(i) / o.odometry_rate_hz;
    if (!goal_sent && t >= o.goal_time_s) {
      rt::msg::Goal g{};
      rt::stamp(g.header, rt::msg::kFrameMapEnu, 1, kStampStartNs + static_cast<std::uint64_t>(std::llround(o.goal_time_s * 1e9)));
      g.goal_id = 1;
      g.command = static_cast<std::uint8_t>(rt::msg::GoalCommand::kFlyTo);
      for (int d = 0; d < 3; ++d) g.position_m[d] = scenario->goal_position_m[d];
      if (auto s = put(*goal_ch, &g, o.goal_time_s); !s) return Unexpected<Error>{s.error()};
      goal_sent = true;
    }
    // Speed ramps from 0 to speed_mps over 1 s from move_time_s; s(t) is its integral.
    const double tm = std::max(0.0, t - o.move_time_s);
    const double v = o.speed_mps * std::min(1.0, tm);
    const double s = tm < 1.0 ? 0.5 * o.speed_mps * tm * tm : o.speed_mps * (0.5 + (tm - 1.0));
    rt::msg::Odometry od{};
    rt::stamp(od.header, rt::msg::kFrameMapEnu, ++odom_seq, kStampStartNs + static_cast<std::uint64_t>(std::llround(t * 1e9)));
    const Eigen::Vector3d p = start + s * dir;
    for (int d = 0; d < 3; ++d) {
      od.position_m[d] = p[d];
      od.velocity_mps[d] = v * dir[d];
    }
    od.orientation_xyzw[2] = std::sin(0.5 * yaw);
    od.orientation_xyzw[3] = std::cos(0.5 * yaw);
    for (int d = 0; d < 6; ++d) od.pose_covariance[d * 7] = 1e-4;
    for (int d = 0; d < 3; ++d) od.velocity_covariance[d * 4] = 1e-4;
    od.estimator_state = static_cast<std::uint8_t>(rt::msg::EstimatorState::kTracking);
    od.source = static_cast<std::uint8_t>(rt::msg::OdometrySource::kGroundTruth);
    if (auto st = put(*odom_ch, &od, t); !st) return Unexpected<Error>{st.error()};
  }
  if (auto c = writer->close(); !c) return Unexpected<Error>{c.error()};
  return report;
}

}  // namespace apace::hil

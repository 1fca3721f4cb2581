// rt/ DDS wrappers over real Cyclone entities (one participant on the loopback config):
// QoS table, write/take round trips, copy counting without shared memory, dropped bad
// samples, transient-local late joiners, waitset wake-ups, errors carrying DDS text.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include "apace/rt/messages.hpp"
#include "apace/rt/periodic_loop.hpp"
#include "rt_test_support.hpp"

namespace apace::rt {
namespace {

using testing::test_domain;
using testing::udp_config;

Participant participant(std::uint32_t salt = 0) {
  auto p = Participant::create({test_domain(salt), udp_config()});
  if (!p) {
    ADD_FAILURE() << p.error().message;
    return Participant{};
  }
  return std::move(*p);
}

template <class Pred>
bool eventually(Pred&& pred, double timeout_s = 3.0) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return pred();
}

TEST(RtQos, OneTablePerProfile) {
  EXPECT_FALSE(qos_spec(QosProfile::kSensorData).reliable);
  EXPECT_EQ(qos_spec(QosProfile::kSensorData).depth, 1);
  EXPECT_TRUE(qos_spec(QosProfile::kLatchedState).reliable);
  EXPECT_TRUE(qos_spec(QosProfile::kLatchedState).transient_local);
  EXPECT_TRUE(qos_spec(QosProfile::kSharedMemoryStream).reliable);
  EXPECT_FALSE(qos_spec(QosProfile::kSharedMemoryStream).transient_local);
  EXPECT_EQ(MessageTraits<msg::Trajectory>::kQos, QosProfile::kLatchedState);
  EXPECT_EQ(MessageTraits<msg::Goal>::kQos, QosProfile::kLatchedState);
  EXPECT_EQ(MessageTraits<msg::Odometry>::kQos, QosProfile::kSensorData);
  EXPECT_EQ(MessageTraits<msg::Setpoint>::kQos, QosProfile::kSensorData);
  EXPECT_EQ(MessageTraits<msg::CameraFrames>::kQos, QosProfile::kSharedMemoryStream);

  // What Cyclone gets is what the table says.
  for (QosProfile p : {QosProfile::kSensorData, QosProfile::kSharedMemoryStream, QosProfile::kLatchedState,
                       QosProfile::kStatus, QosProfile::kSensorDataLatched}) {
    const QosSpec s = qos_spec(p);
    QosHandle q = make_qos(p);
    dds_reliability_kind_t rel{};
    dds_durability_kind_t dur{};
    dds_history_kind_t hist{};
    dds_duration_t block = 0;
    int32_t depth = 0;
    ASSERT_TRUE(dds_qget_reliability(q.get(), &rel, &block));
    ASSERT_TRUE(dds_qget_durability(q.get(), &dur));
    ASSERT_TRUE(dds_qget_history(q.get(), &hist, &depth));
    EXPECT_EQ(rel == DDS_RELIABILITY_RELIABLE, s.reliable) << qos_name(p);
    EXPECT_EQ(dur == DDS_DURABILITY_TRANSIENT_LOCAL, s.transient_local) << qos_name(p);
    EXPECT_EQ(hist, DDS_HISTORY_KEEP_LAST);
    EXPECT_EQ(depth, s.depth);
  }
}

// Lock-step runs: every profile reliable and transient local, deep enough; frames keep depth 1.
TEST(RtQos, LockstepOverride) {
  for (QosProfile p : {QosProfile::kSensorData, QosProfile::kSharedMemoryStream, QosProfile::kLatchedState,
                       QosProfile::kStatus, QosProfile::kSensorDataLatched, QosProfile::kClock}) {
    const QosSpec s = lockstep_spec(p);
    EXPECT_TRUE(s.reliable) << qos_name(p);
    EXPECT_TRUE(s.transient_local) << qos_name(p);
    EXPECT_GT(s.max_blocking_ns, 0) << qos_name(p);
    EXPECT_EQ(s.depth, p == QosProfile::kSharedMemoryStream ? 1 : std::max(kLockstepDepth, qos_spec(p).depth)) << qos_name(p);
  }
  EXPECT_FALSE(lockstep_qos());  // off unless a lock-step process turns it on
  EXPECT_EQ(MessageTraits<msg::Clock>::kQos, QosProfile::kClock);
  EXPECT_TRUE(qos_spec(QosProfile::kClock).reliable);
}

TEST(RtDds, ErrorsCarryTheDdsText) {
  auto bad = Participant::create({test_domain(), "/nonexistent/cyclonedds.xml"});
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("dds_create_domain"), std::string::npos) << bad.error().message;
  EXPECT_NE(bad.error().message.find("/nonexistent/cyclonedds.xml"), std::string::npos) << bad.error().message;
  const DdsError e{DDS_RETCODE_BAD_PARAMETER, dds_strretcode(DDS_RETCODE_BAD_PARAMETER), "dds_write"};
  EXPECT_EQ(describe(e), "dds_write: Bad Parameter (-3)");
}

TEST(RtDds, WriteTakeRoundTripCountsCopies) {
  Participant p = participant();
  auto topic = Topic<msg::Setpoint>::create(p);
  ASSERT_TRUE(topic) << topic.error().message;
  auto writer = Writer<msg::Setpoint>::create(p, *topic);
  auto reader = Reader<msg::Setpoint>::create(p, *topic);
  ASSERT_TRUE(writer && reader);
  EXPECT_FALSE(writer->loan_available());  // UDP config: no shared memory
  ASSERT_TRUE(eventually([&] { return writer->matched_readers() == 1; }));
  for (int i = 1; i <= 3; ++i) {
    auto w = writer->publish([&](msg::Setpoint& s) {
      stamp(s.header, msg::kFrameMapEnu, static_cast<std::uint64_t>(i), 1000u * static_cast<std::uint64_t>(i));
      s.position_m[0] = i;
    });
    ASSERT_TRUE(w) << describe(w.error());
  }
  EXPECT_EQ(writer->counters().copied, 3u);
  EXPECT_EQ(writer->counters().loaned, 0u);
  msg::Setpoint got{};
  ReceiveCounters rx;
  ASSERT_TRUE(eventually([&] { auto r = take_latest_valid(*reader, got, rx); return r && *r; }));
  EXPECT_EQ(got.header.seq, 3u);  // keep-last 1: the newest
  EXPECT_DOUBLE_EQ(got.position_m[0], 3.0);
  auto again = reader->take(got);
  ASSERT_TRUE(again);
  EXPECT_FALSE(*again);  // taken: nothing left
}

TEST(RtDds, BadSamplesAreDroppedAndCounted) {
  Participant p = participant();
  auto topic = Topic<msg::Trajectory>::create(p);
  auto writer = Writer<msg::Trajectory>::create(p, *topic);
  auto reader = Reader<msg::Trajectory>::create(p, *topic);
  ASSERT_TRUE(topic && writer && reader);
  ASSERT_TRUE(eventually([&] { return writer->matched_readers() == 1; }));
  msg::Trajectory t{};
  stamp(t.header, msg::kFrameMapEnu, 1, 1);
  t.knot_span_s = 0.1;
  t.num_position_points = 4;
  ReceiveCounters rx;
  msg::Trajectory got{};

  t.header.version = msg::kVersion + 1;
  ASSERT_TRUE(writer->write(t));
  ASSERT_TRUE(eventually([&] { (void)take_latest_valid(*reader, got, rx); return rx.rejected_version == 1; }));
  t.header.version = msg::kVersion;
  t.position_m[4] = std::numeric_limits<double>::quiet_NaN();
  ASSERT_TRUE(writer->write(t));
  ASSERT_TRUE(eventually([&] { (void)take_latest_valid(*reader, got, rx); return rx.rejected_invalid == 1; }));
  EXPECT_EQ(rx.accepted, 0u);
  t.position_m[4] = 1.0;
  t.header.seq = 7;
  ASSERT_TRUE(writer->write(t));
  ASSERT_TRUE(eventually([&] { auto r = take_latest_valid(*reader, got, rx); return r && *r; }));
  EXPECT_EQ(got.header.seq, 7u);
  EXPECT_EQ(rx.accepted, 1u);
  EXPECT_EQ(rx.rejected(), 2u);
}

TEST(RtDds, LatchedTrajectoryReachesLateJoiner) {
  Participant p = participant();
  auto topic = Topic<msg::Trajectory>::create(p);
  auto writer = Writer<msg::Trajectory>::create(p, *topic);
  ASSERT_TRUE(topic && writer);
  msg::Trajectory t{};
  stamp(t.header, msg::kFrameMapEnu, 5, 1);
  t.plan_id = 9;
  t.knot_span_s = 0.1;
  t.num_position_points = 4;
  ASSERT_TRUE(writer->write(t));
  // A second participant (another process, in effect) joins after the write.
  Participant late = participant();
  auto late_topic = Topic<msg::Trajectory>::create(late);
  auto reader = Reader<msg::Trajectory>::create(late, *late_topic);
  ASSERT_TRUE(late_topic && reader);
  msg::Trajectory got{};
  ReceiveCounters rx;
  ASSERT_TRUE(eventually([&] { auto r = take_latest_valid(*reader, got, rx); return r && *r; }, 5.0));
  EXPECT_EQ(got.plan_id, 9u);
}

TEST(RtDds, WaitSetWakesOnDataAndOnTrigger) {
  Participant p = participant();
  auto topic = Topic<msg::Goal>::create(p);
  auto writer = Writer<msg::Goal>::create(p, *topic);
  auto reader = Reader<msg::Goal>::create(p, *topic);
  auto ws = WaitSet::create(p);
  ASSERT_TRUE(topic && writer && reader && ws);
  ASSERT_TRUE(ws->attach_reader(reader->get()));
  auto idle = ws->wait(20'000'000);
  ASSERT_TRUE(idle);
  EXPECT_EQ(*idle, 0);  // timeout, nothing triggered
  ASSERT_TRUE(eventually([&] { return writer->matched_readers() == 1; }));
  msg::Goal g{};
  stamp(g.header, msg::kFrameMapEnu, 1, 1);
  ASSERT_TRUE(writer->write(g));
  auto woke = ws->wait(2'000'000'000);
  ASSERT_TRUE(woke);
  EXPECT_GE(*woke, 1);
  msg::Goal got{};
  ReceiveCounters rx;
  ASSERT_TRUE(take_latest_valid(*reader, got, rx));
  std::thread t([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    ws->trigger();
  });
  const std::uint64_t t0 = monotonic_ns();
  auto trig = ws->wait(5'000'000'000);
  t.join();
  ASSERT_TRUE(trig);
  EXPECT_GE(*trig, 1);
  EXPECT_LT(monotonic_ns() - t0, 2'000'000'000u);
}

}  // namespace
}  // namespace apace::rt

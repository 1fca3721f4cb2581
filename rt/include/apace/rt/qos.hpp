#pragma once
// The one QoS table: every topic names a profile; every profile is defined here.
#include <dds/dds.h>

#include <cstdint>
#include <string_view>

namespace apace::rt {

enum class QosProfile {
  kSensorData,      // best effort, volatile, keep last 1: newest wins (odometry, features, setpoints)
  kSharedMemoryStream,  // reliable, volatile, keep last 1: large frames (a lost fragment never half-delivers a
                        // frame); the writer QoS Cyclone's shared-memory documentation lists
  kLatchedState,    // reliable, transient local, keep last 1: a late joiner gets the latest (trajectory, goal)
  kStatus,          // reliable, volatile, keep last 4 (planner and loop status)
  kSensorDataLatched,  // best effort, transient local, keep last 1: what PX4's uXRCE-DDS client
                       // writes on fmu/out (our readers of vehicle_status / vehicle_odometry)
  kClock,           // reliable, transient local, keep last 16: lock-step Clock_ / ClockAck_
};

struct QosSpec {
  bool reliable = false;
  bool transient_local = false;
  std::int32_t depth = 1;
  std::int64_t max_blocking_ns = 0;  // reliable writers: how long a write may block on a full history
};

QosSpec qos_spec(QosProfile profile) noexcept;
// Lock-step runs (clock.source: lockstep, apace-replay --deterministic) lose nothing and
// survive late matching: every profile becomes reliable and transient local with a history
// of at least kLockstepDepth (camera frames keep theirs: a frame is 600 kB). Set once at
// start-up, before any writer or reader is created; make_qos applies it.
inline constexpr std::int32_t kLockstepDepth = 16;
void set_lockstep_qos(bool on) noexcept;
bool lockstep_qos() noexcept;
QosSpec lockstep_spec(QosProfile profile) noexcept;  // what make_qos uses when lockstep_qos()
std::string_view qos_name(QosProfile profile) noexcept;

// dds_qos_t owned for one create call.
class QosHandle {
 public:
  explicit QosHandle(dds_qos_t* q) : q_(q) {}
  QosHandle(const QosHandle&) = delete;
  QosHandle& operator=(const QosHandle&) = delete;
  ~QosHandle() { dds_delete_qos(q_); }
  const dds_qos_t* get() const noexcept { return q_; }

 private:
  dds_qos_t* q_;
};
QosHandle make_qos(QosProfile profile);

}  // namespace apace::rt

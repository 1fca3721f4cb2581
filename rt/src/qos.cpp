#include "apace/rt/qos.hpp"

#include <atomic>

namespace apace::rt {

QosSpec qos_spec(QosProfile profile) noexcept {
  switch (profile) {
    case QosProfile::kSensorData: return {false, false, 1, 0};
    case QosProfile::kSharedMemoryStream: return {true, false, 1, 0};
    case QosProfile::kLatchedState: return {true, true, 1, 10'000'000};
    case QosProfile::kStatus: return {true, false, 4, 0};
    case QosProfile::kSensorDataLatched: return {false, true, 1, 0};
    case QosProfile::kClock: return {true, true, 16, 100'000'000};
  }
  return {};
}

namespace {
std::atomic<bool> g_lockstep{false};
}  // namespace

void set_lockstep_qos(bool on) noexcept { g_lockstep.store(on); }
bool lockstep_qos() noexcept { return g_lockstep.load(); }

QosSpec lockstep_spec(QosProfile profile) noexcept {
  QosSpec s = qos_spec(profile);
  s.reliable = true;
  s.transient_local = true;
  if (profile != QosProfile::kSharedMemoryStream && s.depth < kLockstepDepth) s.depth = kLockstepDepth;
  if (s.max_blocking_ns < 100'000'000) s.max_blocking_ns = 100'000'000;
  return s;
}

std::string_view qos_name(QosProfile profile) noexcept {
  switch (profile) {
    case QosProfile::kSensorData: return "sensor_data";
    case QosProfile::kSharedMemoryStream: return "shm_stream";
    case QosProfile::kLatchedState: return "latched_state";
    case QosProfile::kStatus: return "status";
    case QosProfile::kSensorDataLatched: return "sensor_data_latched";
    case QosProfile::kClock: return "clock";
  }
  return "?";
}

QosHandle make_qos(QosProfile profile) {
  const QosSpec s = lockstep_qos() ? lockstep_spec(profile) : qos_spec(profile);
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, s.reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT,
                       s.max_blocking_ns);
  dds_qset_durability(q, s.transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, s.depth);
  return QosHandle(q);
}

}  // namespace apace::rt

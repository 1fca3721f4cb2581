#include "apace/rt/dds.hpp"

namespace apace::rt {

std::string describe(const DdsError& e) {
  return std::string(e.what) + ": " + e.text + " (" + std::to_string(e.code) + ")";
}

void Entity::reset() noexcept {
  if (e_ > 0) dds_delete(e_);
  e_ = 0;
}

Result<Participant> Participant::create(const ParticipantOptions& options) {
  Participant p;
  p.domain_id_ = options.domain_id;
  if (!options.config_file.empty()) {
    const std::string uri = "file://" + options.config_file;
    const dds_entity_t d = dds_create_domain(options.domain_id, uri.c_str());
    // PRECONDITION_NOT_MET: this process already created the domain (a second participant
    // in it shares that domain and its configuration).
    if (d < 0 && d != DDS_RETCODE_PRECONDITION_NOT_MET)
      return make_error(ErrorCode::kIoError, "domain " + std::to_string(options.domain_id) + " with " +
                                                 options.config_file + ": " +
                                                 describe(DdsError{d, dds_strretcode(d), "dds_create_domain"}));
    if (d > 0) p.domain_ = Entity(d);
  }
  const dds_entity_t pp = dds_create_participant(options.domain_id, nullptr, nullptr);
  if (pp < 0)
    return make_error(ErrorCode::kIoError, "participant in domain " + std::to_string(options.domain_id) + ": " +
                                               describe(DdsError{pp, dds_strretcode(pp), "dds_create_participant"}));
  p.participant_ = Entity(pp);
  return p;
}

Result<WaitSet> WaitSet::create(const Participant& p) {
  WaitSet ws;
  const dds_entity_t w = dds_create_waitset(p.get());
  if (w < 0) return make_error(ErrorCode::kIoError, describe(DdsError{w, dds_strretcode(w), "dds_create_waitset"}));
  ws.waitset_ = Entity(w);
  const dds_entity_t g = dds_create_guardcondition(p.get());
  if (g < 0)
    return make_error(ErrorCode::kIoError, describe(DdsError{g, dds_strretcode(g), "dds_create_guardcondition"}));
  ws.guard_ = Entity(g);
  if (const dds_return_t rc = dds_waitset_attach(w, g, 0); rc != DDS_RETCODE_OK)
    return make_error(ErrorCode::kIoError, describe(DdsError{rc, dds_strretcode(rc), "dds_waitset_attach"}));
  return ws;
}

Status WaitSet::attach_reader(dds_entity_t reader) {
  if (const dds_return_t rc = dds_set_status_mask(reader, DDS_DATA_AVAILABLE_STATUS); rc != DDS_RETCODE_OK)
    return make_error(ErrorCode::kIoError, describe(DdsError{rc, dds_strretcode(rc), "dds_set_status_mask"}));
  if (const dds_return_t rc = dds_waitset_attach(waitset_.get(), reader, reader); rc != DDS_RETCODE_OK)
    return make_error(ErrorCode::kIoError, describe(DdsError{rc, dds_strretcode(rc), "dds_waitset_attach"}));
  return {};
}

DdsResult<int> WaitSet::wait(std::int64_t timeout_ns) noexcept {
  const dds_return_t n = dds_waitset_wait(waitset_.get(), nullptr, 0, timeout_ns);
  if (n < 0) return dds_error(n, "dds_waitset_wait");
  // Reset the guard so the next wait blocks again.
  bool triggered = false;
  dds_take_guardcondition(guard_.get(), &triggered);
  return static_cast<int>(n);
}

void WaitSet::trigger() noexcept { dds_set_guardcondition(guard_.get(), true); }

}  // namespace apace::rt

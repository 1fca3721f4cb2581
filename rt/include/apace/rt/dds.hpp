#pragma once
// RAII wrappers over Cyclone DDS's C API: domain + participant, topic, writer, reader,
// waitset and guard condition. Creation (start-up) returns apace::Result with the DDS error
// text; the data path returns DdsResult (a return code and Cyclone's static error text:
// no allocation, no exceptions).
//
// Writers loan a sample from iceoryx shared memory when Cyclone reports a loan available
// (SHM on, RouDi running, QoS and type eligible) and otherwise fill a sample owned by the
// writer and let Cyclone copy (serialize) it; both paths are counted.
#include <dds/dds.h>
#include <dds/ddsc/dds_loan_api.h>

#include <cstdint>
#include <string>
#include <utility>

#include "apace/core/error.hpp"
#include "apace/rt/qos.hpp"

namespace apace::rt {

struct DdsError {
  dds_return_t code = DDS_RETCODE_OK;
  const char* text = "";  // dds_strretcode(code) or a static description; never freed
  const char* what = "";  // the call that failed
};
template <class T>
using DdsResult = Expected<T, DdsError>;
inline Unexpected<DdsError> dds_error(dds_return_t rc, const char* what) {
  return Unexpected<DdsError>{DdsError{rc, dds_strretcode(rc), what}};
}
// "dds_create_writer: Bad parameter" for start-up messages.
std::string describe(const DdsError& e);

// Owns one dds_entity_t; deleting it deletes its children.
class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t e) : e_(e) {}
  Entity(Entity&& o) noexcept : e_(std::exchange(o.e_, 0)) {}
  Entity& operator=(Entity&& o) noexcept {
    if (this != &o) {
      reset();
      e_ = std::exchange(o.e_, 0);
    }
    return *this;
  }
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  ~Entity() { reset(); }
  dds_entity_t get() const noexcept { return e_; }
  bool valid() const noexcept { return e_ > 0; }
  void reset() noexcept;

 private:
  dds_entity_t e_ = 0;
};

struct ParticipantOptions {
  std::uint32_t domain_id = 0;
  // Cyclone configuration: an XML file. Empty: Cyclone's defaults / CYCLONEDDS_URI.
  std::string config_file;
};

// A domain created from an explicit configuration and one participant in it.
class Participant {
 public:
  static Result<Participant> create(const ParticipantOptions& options);
  dds_entity_t get() const noexcept { return participant_.get(); }
  std::uint32_t domain_id() const noexcept { return domain_id_; }

 private:
  Entity domain_;       // destroyed last (members are destroyed in reverse order)
  Entity participant_;
  std::uint32_t domain_id_ = 0;
};

// Generated message type T with MessageTraits<T> (messages.hpp): descriptor, topic, QoS.
template <class T>
struct MessageTraits;

template <class T>
class Topic {
 public:
  static Result<Topic> create(const Participant& p) { return create(p, MessageTraits<T>::kTopic); }
  // The type on another topic name (the QoS stays the type's).
  static Result<Topic> create(const Participant& p, const char* name) {
    const dds_entity_t t = dds_create_topic(p.get(), MessageTraits<T>::descriptor(), name, nullptr, nullptr);
    if (t < 0) return make_error(ErrorCode::kIoError, std::string("topic ") + name + ": " +
                                                          describe(DdsError{t, dds_strretcode(t), "dds_create_topic"}));
    Topic topic;
    topic.entity_ = Entity(t);
    return topic;
  }
  dds_entity_t get() const noexcept { return entity_.get(); }

 private:
  Entity entity_;
};

// Counters of a writer's hand-off path.
struct WriteCounters {
  std::uint64_t loaned = 0;  // written through a shared-memory loan (zero copy)
  std::uint64_t copied = 0;  // written from the writer-owned sample (serialized copy)
  std::uint64_t failed = 0;
};

template <class T>
class Writer {
 public:
  static Result<Writer> create(const Participant& p, const Topic<T>& topic) {
    QosHandle qos = make_qos(MessageTraits<T>::kQos);
    const dds_entity_t w = dds_create_writer(p.get(), topic.get(), qos.get(), nullptr);
    if (w < 0) return make_error(ErrorCode::kIoError, std::string("writer ") + MessageTraits<T>::kTopic + ": " +
                                                          describe(DdsError{w, dds_strretcode(w), "dds_create_writer"}));
    Writer writer;
    writer.entity_ = Entity(w);
    writer.loan_available_ = dds_is_loan_available(w);
    writer.scratch_ = new T{};  // start-up allocation; reused for every copied write
    return writer;
  }
  Writer() = default;
  Writer(Writer&& o) noexcept
      : entity_(std::move(o.entity_)), scratch_(std::exchange(o.scratch_, nullptr)),
        loan_available_(o.loan_available_), counters_(o.counters_) {}
  Writer& operator=(Writer&& o) noexcept {
    if (this != &o) {
      entity_ = std::move(o.entity_);
      delete scratch_;
      scratch_ = std::exchange(o.scratch_, nullptr);
      loan_available_ = o.loan_available_;
      counters_ = o.counters_;
    }
    return *this;
  }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;
  ~Writer() {
    entity_.reset();
    delete scratch_;
  }

  // Fills a sample in place (fill(T&)) and writes it: in a loaned shared-memory chunk when
  // available, else in the writer's own sample. The sample's previous content is unspecified:
  // fill must set every field it relies on.
  template <class Fill>
  DdsResult<void> publish(Fill&& fill) noexcept {
    if (loan_available_) {
      void* chunk = nullptr;
      const dds_return_t rc = dds_loan_sample(entity_.get(), &chunk);
      if (rc == DDS_RETCODE_OK && chunk != nullptr) {
        fill(*static_cast<T*>(chunk));
        const dds_return_t wr = dds_write(entity_.get(), chunk);
        if (wr != DDS_RETCODE_OK) {
          ++counters_.failed;
          return dds_error(wr, "dds_write(loan)");
        }
        ++counters_.loaned;
        return {};
      }
      // No chunk (pool exhausted or RouDi gone): fall through to the copy path.
    }
    fill(*scratch_);
    const dds_return_t wr = dds_write(entity_.get(), scratch_);
    if (wr != DDS_RETCODE_OK) {
      ++counters_.failed;
      return dds_error(wr, "dds_write");
    }
    ++counters_.copied;
    return {};
  }
  DdsResult<void> write(const T& sample) noexcept {
    return publish([&](T& out) { out = sample; });
  }

  bool loan_available() const noexcept { return loan_available_; }
  const WriteCounters& counters() const noexcept { return counters_; }
  dds_entity_t get() const noexcept { return entity_.get(); }
  // Readers currently matched (start-up / test helper).
  std::uint32_t matched_readers() const noexcept {
    dds_publication_matched_status_t st{};
    if (dds_get_publication_matched_status(entity_.get(), &st) != DDS_RETCODE_OK) return 0;
    return st.current_count;
  }

 private:
  Entity entity_;
  T* scratch_ = nullptr;
  bool loan_available_ = false;
  WriteCounters counters_;
};

template <class T>
class Reader {
 public:
  static Result<Reader> create(const Participant& p, const Topic<T>& topic) {
    QosHandle qos = make_qos(MessageTraits<T>::kQos);
    const dds_entity_t r = dds_create_reader(p.get(), topic.get(), qos.get(), nullptr);
    if (r < 0) return make_error(ErrorCode::kIoError, std::string("reader ") + MessageTraits<T>::kTopic + ": " +
                                                          describe(DdsError{r, dds_strretcode(r), "dds_create_reader"}));
    Reader reader;
    reader.entity_ = Entity(r);
    return reader;
  }

  // Takes at most one sample into `out` (copy; Cyclone hands a loan back internally when SHM
  // delivered it). Returns true when a valid-data sample was taken.
  DdsResult<bool> take(T& out) noexcept {
    void* buf[1] = {nullptr};
    dds_sample_info_t info[1];
    const dds_return_t n = dds_take(entity_.get(), buf, info, 1, 1);
    if (n < 0) return dds_error(n, "dds_take");
    if (n == 0) return false;
    bool got = false;
    if (info[0].valid_data) {
      out = *static_cast<const T*>(buf[0]);
      got = true;
    }
    dds_return_loan(entity_.get(), buf, n);
    return got;
  }

  // Visits at most one sample without copying it (the loaned buffer is returned after
  // visit(const T&); invalid-data samples such as disposals are not visited). Returns how
  // many samples were taken (0: the reader was empty).
  template <class Visit>
  DdsResult<int> take_visit(Visit&& visit) noexcept {
    void* buf[1] = {nullptr};
    dds_sample_info_t info[1];
    const dds_return_t n = dds_take(entity_.get(), buf, info, 1, 1);
    if (n < 0) return dds_error(n, "dds_take");
    if (n == 0) return 0;
    if (info[0].valid_data) visit(*static_cast<const T*>(buf[0]));
    dds_return_loan(entity_.get(), buf, n);
    return static_cast<int>(n);
  }

  dds_entity_t get() const noexcept { return entity_.get(); }
  std::uint32_t matched_writers() const noexcept {
    dds_subscription_matched_status_t st{};
    if (dds_get_subscription_matched_status(entity_.get(), &st) != DDS_RETCODE_OK) return 0;
    return st.current_count;
  }

 private:
  Entity entity_;
};

// A waitset with data-available readers and one guard condition (to wake it for shutdown).
class WaitSet {
 public:
  static Result<WaitSet> create(const Participant& p);
  // Wakes wait() when `reader` has data. Start-up only.
  Status attach_reader(dds_entity_t reader);
  // Blocks until data or the guard fires or timeout_ns passes; returns how many triggered.
  DdsResult<int> wait(std::int64_t timeout_ns) noexcept;
  void trigger() noexcept;  // async-signal-unsafe; call from a thread, not a signal handler

 private:
  Entity waitset_;
  Entity guard_;
};

}  // namespace apace::rt

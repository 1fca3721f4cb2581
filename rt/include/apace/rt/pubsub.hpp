#pragma once
// uORB-style handles over the DDS wrappers (dds.hpp), one per topic a node uses:
//   Subscription<T>  update() takes every waiting sample and keeps the newest one that passes
//                    check() (version, finite and in range); get() is that sample
//   Publication<T>   publish(fill) through a shared-memory loan when there is one, or
//                    write(sample) from a copy
// Each owns its topic and reader or writer. After creation nothing allocates or throws, and a
// DDS error is counted into the node's counter (NodeContext::dds_errors), not returned.
#include <cstdint>
#include <string>

#include "apace/rt/dds.hpp"
#include "apace/rt/messages.hpp"

namespace apace::rt {

template <class T>
class Subscription {
 public:
  static Result<Subscription> create(const Participant& p, std::uint64_t& dds_errors,
                                     const std::string& name = MessageTraits<T>::kTopic) {
    auto topic = Topic<T>::create(p, name);
    if (!topic) return Unexpected<Error>{topic.error()};
    auto reader = Reader<T>::create(p, *topic);
    if (!reader) return Unexpected<Error>{reader.error()};
    return Subscription(std::move(*topic), std::move(*reader), dds_errors);
  }

  // True when a new valid sample replaced get().
  bool update() noexcept {
    auto r = take_latest_valid(reader_, latest_, rx_);
    if (!r) {
      ++*dds_errors_;
      return false;
    }
    received_ = received_ || *r;
    return *r;
  }
  const T& get() const noexcept { return latest_; }
  bool received() const noexcept { return received_; }  // get() holds a valid sample
  const ReceiveCounters& counters() const noexcept { return rx_; }
  // For nodes that take every sample (take_visit) instead of the newest one.
  ReceiveCounters& counters() noexcept { return rx_; }
  Reader<T>& reader() noexcept { return reader_; }
  const Reader<T>& reader() const noexcept { return reader_; }
  void count_dds_error() noexcept { ++*dds_errors_; }

 private:
  Subscription(Topic<T> topic, Reader<T> reader, std::uint64_t& dds_errors)
      : topic_(std::move(topic)), reader_(std::move(reader)), dds_errors_(&dds_errors) {}
  Topic<T> topic_;  // before reader_: destroyed after it
  Reader<T> reader_;
  T latest_{};
  ReceiveCounters rx_;
  std::uint64_t* dds_errors_;
  bool received_ = false;
};

template <class T>
class Publication {
 public:
  static Result<Publication> create(const Participant& p, std::uint64_t& dds_errors,
                                    const std::string& name = MessageTraits<T>::kTopic) {
    auto topic = Topic<T>::create(p, name);
    if (!topic) return Unexpected<Error>{topic.error()};
    auto writer = Writer<T>::create(p, *topic);
    if (!writer) return Unexpected<Error>{writer.error()};
    return Publication(std::move(*topic), std::move(*writer), dds_errors);
  }

  // fill(T&) writes the sample in place (a loan when the transport offers one).
  template <class Fill>
  bool publish(Fill&& fill) noexcept {
    if (writer_.publish(static_cast<Fill&&>(fill))) return true;
    ++*dds_errors_;
    return false;
  }
  bool write(const T& sample) noexcept {
    if (writer_.write(sample)) return true;
    ++*dds_errors_;
    return false;
  }
  const WriteCounters& counters() const noexcept { return writer_.counters(); }
  const Writer<T>& writer() const noexcept { return writer_; }

 private:
  Publication(Topic<T> topic, Writer<T> writer, std::uint64_t& dds_errors)
      : topic_(std::move(topic)), writer_(std::move(writer)), dds_errors_(&dds_errors) {}
  Topic<T> topic_;
  Writer<T> writer_;
  std::uint64_t* dds_errors_;
};

}  // namespace apace::rt

#include "apace/rt/rt_log.hpp"

#include <limits.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <mutex>

#include "apace/rt/syscall.hpp"

namespace apace::rt {

namespace {

constexpr std::size_t kReserve = 5;  // "..." and the closing `"\n`

// A bounded multi-producer queue (Vyukov's sequence-per-cell scheme); one consumer at a
// time (the drain mutex).
struct Ring {
  struct Cell {
    std::atomic<std::size_t> seq{0};
    std::uint16_t len = 0;
    char data[kLogLineBytes];
  };
  Ring() noexcept {
    for (std::size_t i = 0; i < kLogRingLines; ++i) cells[i].seq.store(i, std::memory_order_relaxed);
  }
  bool push(const char* line, std::size_t n) noexcept {
    std::size_t pos = head.load(std::memory_order_relaxed);
    Cell* c = nullptr;
    for (;;) {
      c = &cells[pos % kLogRingLines];
      const std::size_t seq = c->seq.load(std::memory_order_acquire);
      const auto dif = static_cast<std::ptrdiff_t>(seq) - static_cast<std::ptrdiff_t>(pos);
      if (dif == 0) {
        if (head.compare_exchange_weak(pos, pos + 1, std::memory_order_relaxed)) break;
      } else if (dif < 0) {
        return false;
      } else {
        pos = head.load(std::memory_order_relaxed);
      }
    }
    std::memcpy(c->data, line, n);
    c->len = static_cast<std::uint16_t>(n);
    c->seq.store(pos + 1, std::memory_order_release);
    return true;
  }
  // Appends the oldest line to out (room bytes); false when the ring is empty or it does not fit.
  bool pop(char* out, std::size_t room, std::size_t& n) noexcept {
    Cell& c = cells[tail % kLogRingLines];
    if (c.seq.load(std::memory_order_acquire) != tail + 1) return false;
    if (c.len > room) return false;
    std::memcpy(out, c.data, c.len);
    n = c.len;
    c.seq.store(tail + kLogRingLines, std::memory_order_release);
    ++tail;
    return true;
  }

  Cell cells[kLogRingLines];
  alignas(64) std::atomic<std::size_t> head{0};
  alignas(64) std::size_t tail = 0;  // under consumer
  std::mutex consumer;
  std::atomic<int> drains{0};
  std::atomic<int> in_flight{0};  // producers between their drain check and their push
  std::atomic<std::uint64_t> queued{0}, dropped{0}, direct{0};
};

Ring& ring() noexcept {
  static Ring r;
  return r;
}

void write_all(int fd, const char* p, std::size_t n) noexcept {
  while (n > 0) {
    const auto w = sys_call("write", [&] { return ::write(fd, p, n); });
    if (!w || *w == 0) return;  // nowhere to log to
    p += *w;
    n -= static_cast<std::size_t>(*w);
  }
}

// Writes what the ring holds.
void drain_ring(int fd) noexcept {
  Ring& r = ring();
  std::lock_guard<std::mutex> lock(r.consumer);
  // One write(2) at most PIPE_BUF long: atomic on a pipe shared with other processes, so
  // lines of several processes never interleave.
  static char batch[PIPE_BUF];  // under the consumer lock
  static_assert(kLogLineBytes <= PIPE_BUF);
  std::size_t used = 0, n = 0;
  for (;;) {
    const bool got = r.pop(batch + used, sizeof(batch) - used, n);
    if (got) used += n;
    if (!got || sizeof(batch) - used < kLogLineBytes) {
      write_all(fd, batch, used);
      used = 0;
      if (!got) break;
    }
  }
}

}  // namespace

std::string_view level_name(LogLevel level) noexcept {
  switch (level) {
    case LogLevel::kDebug: return "debug";
    case LogLevel::kInfo: return "info";
    case LogLevel::kWarn: return "warn";
    case LogLevel::kError: return "error";
  }
  return "info";
}

LogLevel parse_level(std::string_view name) noexcept {
  if (name == "debug") return LogLevel::kDebug;
  if (name == "warn") return LogLevel::kWarn;
  if (name == "error") return LogLevel::kError;
  return LogLevel::kInfo;
}

LogLine::LogLine(std::string_view process, LogLevel level) noexcept {
  *this << process << " level=" << level_name(level) << " msg=\"";
}

std::size_t LogLine::room() const noexcept { return kLogLineBytes - kReserve - n_; }

void LogLine::commit(std::size_t n) noexcept {
  truncated_ = truncated_ || n > room();
  n_ += std::min(n, room());
}

LogLine& LogLine::operator<<(std::string_view s) noexcept {
  const std::size_t take = std::min(s.size(), room());
  std::memcpy(buf_ + n_, s.data(), take);
  n_ += take;
  truncated_ = truncated_ || take < s.size();
  return *this;
}

LogLine& LogLine::operator<<(Fixed f) noexcept {
  char tmp[400];  // the largest double in fixed notation with 6 decimals: 316 characters
  const auto r = std::to_chars(tmp, tmp + sizeof(tmp), f.value, std::chars_format::fixed, f.digits);
  if (r.ec != std::errc()) return *this << "(number)";
  return *this << std::string_view(tmp, static_cast<std::size_t>(r.ptr - tmp));
}

LogLine::~LogLine() {
  if (truncated_) std::memcpy(buf_ + n_, "...", 3), n_ += 3;
  buf_[n_++] = '"';
  buf_[n_++] = '\n';
  Ring& r = ring();
  // Sequentially consistent with the drain's stop: either this line sees the drain gone and is
  // written at once, or the drain waits for its push before its last pass.
  r.in_flight.fetch_add(1);
  const bool queued = r.drains.load() > 0;
  if (queued) {
    if (r.push(buf_, n_)) r.queued.fetch_add(1, std::memory_order_relaxed);
    else r.dropped.fetch_add(1, std::memory_order_relaxed);
  }
  r.in_flight.fetch_sub(1);
  if (queued) return;
  r.direct.fetch_add(1, std::memory_order_relaxed);
  write_all(STDERR_FILENO, buf_, n_);
}

void log_line(std::string_view process, std::string_view level, std::string_view message) noexcept {
  LogLine(process, parse_level(level)) << message;
}

LogCounters log_counters() noexcept {
  const Ring& r = ring();
  return {r.queued.load(std::memory_order_relaxed), r.dropped.load(std::memory_order_relaxed),
          r.direct.load(std::memory_order_relaxed)};
}

LogDrain::LogDrain(int fd, std::uint32_t period_ms) : fd_(fd), period_ms_(std::max<std::uint32_t>(period_ms, 1)) {
  int expected = 0;
  if (!ring().drains.compare_exchange_strong(expected, 1)) return;  // another drain owns the ring
  active_ = true;
  reported_drops_ = ring().dropped.load(std::memory_order_relaxed);
  thread_ = std::thread([this] { run(); });
}

LogDrain::~LogDrain() {
  if (!active_) return;
  stop_.store(true, std::memory_order_relaxed);
  thread_.join();
  drain_now();  // before producers switch to writing at once, so the order holds
  Ring& r = ring();
  r.drains.store(0);
  while (r.in_flight.load() != 0) std::this_thread::yield();
  drain_now();  // what came in between: nothing is pushed any more
}

void LogDrain::drain_now() noexcept {
  drain_ring(fd_);
  report_drops();
}

void LogDrain::run() noexcept {
  while (!stop_.load(std::memory_order_relaxed)) {
    for (std::uint32_t slept = 0; slept < period_ms_ && !stop_.load(std::memory_order_relaxed); ++slept)
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    if (stop_.load(std::memory_order_relaxed)) break;  // the destructor makes the last pass
    drain_now();
  }
}

void LogDrain::report_drops() noexcept {
  const std::uint64_t dropped = ring().dropped.load(std::memory_order_relaxed);
  if (dropped == reported_drops_) return;
  char line[128];
  const int n = std::snprintf(line, sizeof(line), "log level=warn msg=\"%llu lines dropped (the log ring was full)\"\n",
                              static_cast<unsigned long long>(dropped - reported_drops_));
  if (n > 0) write_all(fd_, line, static_cast<std::size_t>(n));
  reported_drops_ = dropped;
}

}  // namespace apace::rt

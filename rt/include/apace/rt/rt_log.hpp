#pragma once
// The real-time-safe logger. A line is built in place (LogLine: fixed buffer, numbers through
// std::to_chars) and pushed into a process-wide ring of fixed-size records (lock-free, several
// producers, static storage). While a LogDrain exists, its thread writes the ring to stderr
// with write(2): the caller never flushes, blocks or allocates. Without a drain (tools, tests,
// a process before its drain starts or after it stops) a line is written at once.
// A full ring drops the line and counts it; the drain reports the count.
// Format (unchanged from the first log_line): `<process> level=<level> msg="<message>"`.
#include <atomic>
#include <charconv>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <thread>
#include <type_traits>

namespace apace::rt {

enum class LogLevel : std::uint8_t { kDebug, kInfo, kWarn, kError };
std::string_view level_name(LogLevel level) noexcept;
// "debug" | "info" | "warn" | "error"; anything else is kInfo.
LogLevel parse_level(std::string_view name) noexcept;

inline constexpr std::size_t kLogLineBytes = 2048;  // longer lines end in "..."; below PIPE_BUF
inline constexpr std::size_t kLogRingLines = 256;

// Fixed-point with `digits` decimals, as std::to_string(double) gives six.
struct Fixed {
  double value;
  int digits = 6;
};

class LogLine {
 public:
  LogLine(std::string_view process, LogLevel level) noexcept;
  ~LogLine();  // closes the line and hands it on (ring or stderr)
  LogLine(const LogLine&) = delete;
  LogLine& operator=(const LogLine&) = delete;

  LogLine& operator<<(std::string_view s) noexcept;
  LogLine& operator<<(const char* s) noexcept { return *this << std::string_view(s ? s : "(null)"); }
  LogLine& operator<<(char c) noexcept { return *this << std::string_view(&c, 1); }
  LogLine& operator<<(bool b) noexcept { return *this << (b ? std::string_view("true") : std::string_view("false")); }
  LogLine& operator<<(Fixed f) noexcept;
  LogLine& operator<<(double v) noexcept { return *this << Fixed{v}; }
  template <class I, std::enable_if_t<std::is_integral_v<I> && !std::is_same_v<I, bool> && !std::is_same_v<I, char>, int> = 0>
  LogLine& operator<<(I v) noexcept {
    char tmp[24];
    const auto r = std::to_chars(tmp, tmp + sizeof(tmp), v);
    return *this << std::string_view(tmp, static_cast<std::size_t>(r.ptr - tmp));
  }
  // For writers that format into a buffer themselves: room() bytes at tail(), then commit(n).
  char* tail() noexcept { return buf_ + n_; }
  std::size_t room() const noexcept;
  void commit(std::size_t n) noexcept;

 private:
  char buf_[kLogLineBytes];
  std::size_t n_ = 0;
  bool truncated_ = false;
};

// The previous interface: one line from a finished message.
void log_line(std::string_view process, std::string_view level, std::string_view message) noexcept;

struct LogCounters {
  std::uint64_t queued = 0;   // lines that went through the ring
  std::uint64_t dropped = 0;  // the ring was full
  std::uint64_t direct = 0;   // written at once (no drain)
};
LogCounters log_counters() noexcept;

// Owns the drain thread (one per process; a second one is inert). It wakes every period,
// writes what the ring holds to fd, and at destruction writes the rest. Lines still in the
// ring when the process dies without unwinding (SIGKILL, abort) are lost.
class LogDrain {
 public:
  explicit LogDrain(int fd = 2, std::uint32_t period_ms = 10);
  ~LogDrain();
  LogDrain(const LogDrain&) = delete;
  LogDrain& operator=(const LogDrain&) = delete;
  bool active() const noexcept { return active_; }

 private:
  // Writes what the ring holds now, then a count of the lines dropped since the last report:
  // from the drain's thread, and once more at destruction.
  void drain_now() noexcept;
  void run() noexcept;
  void report_drops() noexcept;
  std::uint64_t reported_drops_ = 0;
  int fd_;
  std::uint32_t period_ms_;
  bool active_ = false;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace apace::rt

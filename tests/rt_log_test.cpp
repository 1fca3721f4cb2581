// rt_log: the real-time-safe logger. The line format of log_line; numbers without allocation;
// truncation marked; with a drain, lines leave from its thread in order, none torn, from
// several producers; a full ring drops and counts; building and queueing a line allocates
// nothing (malloc counted outside sanitizer builds); without a drain a line goes out at once.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "apace/rt/rt_log.hpp"
#include "support/alloc_guard.hpp"

namespace apace::rt {
namespace {

// A pipe the drain writes to; read() returns what came so far.
struct Pipe {
  int fds[2] = {-1, -1};
  Pipe() {
    EXPECT_EQ(::pipe(fds), 0);
    ::fcntl(fds[0], F_SETFL, O_NONBLOCK);
    ::fcntl(fds[1], F_SETPIPE_SZ, 1 << 20);
  }
  ~Pipe() { ::close(fds[0]), ::close(fds[1]); }
  std::string read() const {
    std::string out;
    char buf[4096];
    for (ssize_t n; (n = ::read(fds[0], buf, sizeof(buf))) > 0;) out.append(buf, static_cast<std::size_t>(n));
    return out;
  }
};

std::vector<std::string> lines_of(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

TEST(RtLog, FormatNumbersAndTruncation) {
  Pipe p;
  {
    LogDrain drain(p.fds[1], 1);
    ASSERT_TRUE(drain.active());
    LogDrain second(p.fds[1], 1);
    EXPECT_FALSE(second.active()) << "one drain per process";
    log_line("apace-test", "warn", "plain message");
    LogLine("apace-test", LogLevel::kInfo) << "n=" << 42 << " u=" << 7u << " big=" << 18446744073709551615ull
                                           << " x=" << 0.5 << " y=" << Fixed{-2.25, 2} << " ok=" << true << ' ' << 'c';
    LogLine(std::string_view("apace-test"), LogLevel::kError) << std::string(3000, 'a');
    LogLine("apace-test", LogLevel::kInfo) << -1e300;
    LogLine line("apace-test", LogLevel::kInfo);
    std::memset(line.tail(), 'b', line.room());
    line.commit(line.room() + 10);  // a writer that claims more than there is: clamped and marked
  }
  const auto lines = lines_of(p.read());
  ASSERT_EQ(lines.size(), 5u);
  EXPECT_EQ(lines[0], "apace-test level=warn msg=\"plain message\"");
  EXPECT_EQ(lines[1], "apace-test level=info msg=\"n=42 u=7 big=18446744073709551615 x=" + std::to_string(0.5) +
                          " y=-2.25 ok=true c\"");
  EXPECT_EQ(lines[2].size() + 1, kLogLineBytes) << "a full record, newline included";
  EXPECT_EQ(lines[2].substr(lines[2].size() - 4), "...\"");
  EXPECT_EQ(lines[3], "apace-test level=info msg=\"" + std::to_string(-1e300) + "\"") << "every digit, as to_string";
  EXPECT_EQ(lines[4].size() + 1, kLogLineBytes);
  EXPECT_EQ(lines[4].substr(lines[4].size() - 4), "...\"");
}

TEST(RtLog, ManyProducersNoTornOrLostLines) {
  Pipe p;
  const LogCounters before = log_counters();
  constexpr int kThreads = 4, kLines = 200;
  {
    LogDrain drain(p.fds[1], 1);
    std::vector<std::thread> producers;
    for (int t = 0; t < kThreads; ++t)
      producers.emplace_back([t] {
        for (int i = 0; i < kLines; ++i) {
          LogLine("apace-test", LogLevel::kInfo) << "producer " << t << " line " << i << " " << std::string(40, 'x');
          if (i % 32 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));  // let the drain keep up
        }
      });
    for (auto& th : producers) th.join();
  }
  const LogCounters after = log_counters();
  const auto lines = lines_of(p.read());
  const std::uint64_t queued = after.queued - before.queued, dropped = after.dropped - before.dropped;
  EXPECT_EQ(queued + dropped, static_cast<std::uint64_t>(kThreads * kLines));
  std::set<std::string> distinct;
  std::vector<int> last(kThreads, -1);
  std::size_t written = 0;
  for (const std::string& l : lines) {
    if (l.rfind("log level=warn", 0) == 0) continue;  // the drain's dropped-lines report
    ++written;
    int t = -1, i = -1;
    ASSERT_EQ(std::sscanf(l.c_str(), "apace-test level=info msg=\"producer %d line %d", &t, &i), 2) << l;
    ASSERT_TRUE(t >= 0 && t < kThreads);
    EXPECT_EQ(l, "apace-test level=info msg=\"producer " + std::to_string(t) + " line " + std::to_string(i) + " " +
                     std::string(40, 'x') + "\"");
    EXPECT_GT(i, last[t]) << "one producer's lines stay in order";
    last[t] = i;
    distinct.insert(l);
  }
  EXPECT_EQ(written, queued);
  EXPECT_EQ(distinct.size(), written);
}

TEST(RtLog, FullRingDropsAndCounts) {
  Pipe p;
  const LogCounters before = log_counters();
  const std::size_t extra = 40;
  {
    LogDrain drain(p.fds[1], 60'000);  // does not wake during the test: only its last pass drains
    for (std::size_t i = 0; i < kLogRingLines + extra; ++i) LogLine("apace-test", LogLevel::kDebug) << i;
  }
  const LogCounters after = log_counters();
  EXPECT_EQ(after.queued - before.queued, kLogRingLines);
  EXPECT_EQ(after.dropped - before.dropped, extra);
  auto lines = lines_of(p.read());
  ASSERT_FALSE(lines.empty());
  EXPECT_EQ(lines.back(), "log level=warn msg=\"" + std::to_string(extra) + " lines dropped (the log ring was full)\"");
  lines.pop_back();
  ASSERT_EQ(lines.size(), kLogRingLines);
  EXPECT_EQ(lines.front(), "apace-test level=debug msg=\"0\"");
  EXPECT_EQ(lines.back(), "apace-test level=debug msg=\"" + std::to_string(kLogRingLines - 1) + "\"");
}

TEST(RtLog, QueueingALineAllocatesNothing) {
  Pipe p;
  LogDrain drain(p.fds[1], 1);
  LogLine("apace-test", LogLevel::kInfo) << "warm " << 1 << " " << 2.5;  // first use of the ring
  std::size_t allocations = 0;
  const std::uint64_t queued_before = log_counters().queued;
  {
    apace::testing::AllocationGuard guard;  // aborts at an allocating call, with its stack
    for (int i = 0; i < 100; ++i) {
      LogLine("apace-test", LogLevel::kWarn) << "iteration " << i << " value " << 0.1 * i << " " << Fixed{1.0 / 3, 3};
      log_line("apace-test", "info", "a finished message");
    }
    allocations = guard.count();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(log_counters().queued - queued_before, 200u) << "through the ring, not written at once";
}

TEST(RtLog, WithoutADrainALineGoesOutAtOnce) {
  const LogCounters before = log_counters();
  ::testing::internal::CaptureStderr();
  log_line("apace-test", "error", "right now");
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(err, "apace-test level=error msg=\"right now\"\n");
  EXPECT_EQ(log_counters().direct - before.direct, 1u);
}

}  // namespace
}  // namespace apace::rt

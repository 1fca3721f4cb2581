// apace-plan's LTTng-UST events, captured for real: this test starts its own session daemon
// (or uses the one already running), records one APACE plan and reads it with babeltrace2.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <thread>

#include "support/planner_configs.hpp"
#include <cstdio>

namespace {

namespace fs = std::filesystem;

int shell(const std::string& cmd) {
  const int status = std::system((cmd + " >/dev/null 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string capture(const std::string& cmd) {
  std::string out;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (p == nullptr) return out;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  ::pclose(p);
  return out;
}

// A session daemon for the test's lifetime: started here and stopped by PID, unless one was
// already running (then it is left alone).
class SessionDaemon {
 public:
  SessionDaemon() {
    if (shell("lttng list") == 0) return;  // one is running and answers
    pid_ = ::fork();
    if (pid_ == 0) {
      ::execlp("lttng-sessiond", "lttng-sessiond", "--no-kernel", "--quiet", static_cast<char*>(nullptr));
      ::_exit(127);
    }
    for (int i = 0; i < 100 && shell("lttng list") != 0; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
  ~SessionDaemon() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGTERM);
    int status = 0;
    for (int i = 0; i < 50 && ::waitpid(pid_, &status, WNOHANG) == 0; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    if (::waitpid(pid_, &status, WNOHANG) == 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, &status, 0);
    }
  }
  bool ready() const { return shell("lttng list") == 0; }

 private:
  pid_t pid_ = -1;
};

TEST(LttngTrace, OneApacePlanGivesItsPlanAndStageEvents) {
  if (!std::string(APACE_TEST_LAUNCHER).empty())
    GTEST_SKIP() << "cross build: the emulator's timeout wrapper runs apace-plan under another PID than the "
                    "session's vpid filter names, and an emulated tracer is not what the Orin runs; trace on the target";
  ASSERT_EQ(shell("command -v lttng"), 0) << "lttng (lttng-tools) missing: run scripts/install-deps";
  ASSERT_EQ(shell("command -v babeltrace2"), 0) << "babeltrace2 missing: run scripts/install-deps";
  const SessionDaemon daemon;
  ASSERT_TRUE(daemon.ready()) << "no LTTng session daemon answers";

  const std::string session = "apace_test_" + std::to_string(::getpid());
  const fs::path dir = fs::temp_directory_path() / session;
  fs::remove_all(dir);
  const auto cfg = dir.string() + ".yaml";
  { std::ofstream(cfg) << apace::testing::kIterationBudgetsOnlyYaml; }
  // Other apace processes may be tracing-enabled on this machine at the same time (the
  // session sees every process): fork first, record only the child's pid, then let it exec.
  int go[2];
  ASSERT_EQ(::pipe(go), 0);
  const std::string tool = std::string(APACE_BINARY_DIR) + "/bin/apace-plan";
  const std::string scenario = std::string(APACE_SOURCE_DIR) + "/scenarios/paper_room.yaml";
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(go[1]);
    char byte = 0;
    if (::read(go[0], &byte, 1) != 1) ::_exit(126);
    ::freopen("/dev/null", "w", stdout);
    ::execl(tool.c_str(), tool.c_str(), "--scenario", scenario.c_str(), "--config", cfg.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::close(go[0]);
  const std::string filter = "'$ctx.vpid == " + std::to_string(child) + "'";
  const bool armed = shell("lttng create " + session + " --output=" + dir.string()) == 0 &&
                     shell("lttng add-context -u -s " + session + " -t vpid") == 0 &&
                     shell("lttng enable-event -u -s " + session + " 'apace:*' --filter " + filter) == 0 &&
                     shell("lttng start " + session) == 0;
  const char byte = 1;
  EXPECT_EQ(::write(go[1], &byte, 1), 1);
  ::close(go[1]);
  int status = 0;
  ::waitpid(child, &status, 0);
  shell("lttng stop " + session);
  shell("lttng destroy " + session);
  ASSERT_TRUE(armed) << "could not set up the LTTng session";
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "apace-plan failed, status " << status;

  const std::string text = capture("babeltrace2 " + dir.string());
  EXPECT_NE(text.find("apace:plan_begin"), std::string::npos) << text;
  EXPECT_NE(text.find("planner = \"apace\""), std::string::npos) << text;
  EXPECT_NE(text.find("status = \"ok\""), std::string::npos) << text;
  const std::regex stage_end("apace:stage_end: .*stage = \"([a-z_]+)\", iterations = ([0-9]+)");
  std::vector<std::string> stages;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), stage_end); it != std::sregex_iterator(); ++it) {
    stages.push_back((*it)[1]);
  }
  EXPECT_EQ(stages, (std::vector<std::string>{"frontend", "position", "yaw_search", "yaw"})) << text;
  fs::remove_all(dir);
  fs::remove(cfg);
}

}  // namespace

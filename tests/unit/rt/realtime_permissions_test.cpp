// Flight mode refuses to start without real-time permissions; development mode runs without them and
// says so once. The test machine may well be root, so each case runs in a forked child that first takes
// the permissions away for real: RLIMIT_RTPRIO 0, RLIMIT_MEMLOCK 64 KiB, and CAP_SYS_NICE and
// CAP_IPC_LOCK dropped from its capability sets with the capset system call.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <functional>
#include <string>
#include <thread>

#include <linux/capability.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "rt/executive.hpp"
#include "rt/realtime.hpp"

namespace ballast::rt {
namespace {

struct ChildResult {
  int exit_code = -1;
  std::string stderr_text;
};

/// Runs `body` in a forked child whose stderr is captured; the child exits with body's return value.
ChildResult run_in_child(const std::function<int()>& body) {
  int pipe_fds[2];
  if (pipe(pipe_fds) != 0) return {};
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    close(pipe_fds[0]);
    dup2(pipe_fds[1], STDERR_FILENO);
    close(pipe_fds[1]);
    const int code = body();
    _exit(code);
  }
  close(pipe_fds[1]);
  ChildResult result;
  char buffer[4096];
  for (;;) {
    const ssize_t n = read(pipe_fds[0], buffer, sizeof(buffer));
    if (n <= 0) break;
    result.stderr_text.append(buffer, static_cast<std::size_t>(n));
  }
  close(pipe_fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return result;
}

/// In the child: take away every real-time permission. Returns false if the kernel refused.
bool drop_realtime_permissions() {
  const rlimit no_rtprio{0, 0};
  const rlimit small_memlock{64 * 1024, 64 * 1024};
  if (setrlimit(RLIMIT_RTPRIO, &no_rtprio) != 0 || setrlimit(RLIMIT_MEMLOCK, &small_memlock) != 0) return false;
  __user_cap_header_struct header{};
  header.version = _LINUX_CAPABILITY_VERSION_3;
  header.pid = 0;
  __user_cap_data_struct data[_LINUX_CAPABILITY_U32S_3] = {};
  if (syscall(SYS_capget, &header, data) != 0) return false;
  for (int cap : {CAP_SYS_NICE, CAP_IPC_LOCK}) {
    const auto word = static_cast<std::size_t>(cap / 32);
    const std::uint32_t mask = ~(1U << (cap % 32));
    data[word].effective &= mask;
    data[word].permitted &= mask;
    data[word].inheritable &= mask;
  }
  if (syscall(SYS_capset, &header, data) != 0) return false;
  return !has_effective_capability(CAP_SYS_NICE) && !has_effective_capability(CAP_IPC_LOCK);
}

constexpr int kPermissionsStillThere = 10;
constexpr int kStartedAnyway = 11;
constexpr int kTaskRan = 12;
constexpr int kRefused = 0;

TEST(RealtimePermissions, ChildReallyLosesThem) {
  const ChildResult child = run_in_child([] {
    if (!drop_realtime_permissions()) return kPermissionsStillThere;
    sched_param param{};
    param.sched_priority = 10;
    const bool fifo = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param) == 0;
    // The raw system call: sanitizer runtimes turn the libc mlockall() into a no-op that succeeds.
    const bool locked = syscall(SYS_mlockall, MCL_CURRENT | MCL_FUTURE) == 0;
    return fifo || locked ? kPermissionsStillThere : 0;
  });
  EXPECT_EQ(child.exit_code, 0) << child.stderr_text;
}

TEST(RealtimePermissions, FlightModeRefusesToStartAndSaysWhatIsMissingAndHowToGrantIt) {
  const ChildResult child = run_in_child([] {
    if (!drop_realtime_permissions()) return kPermissionsStillThere;
    std::atomic<int> runs{0};
    auto task = [&](TimeNs) { runs.fetch_add(1); };
    const TaskSpec table[] = {
        {"guidance", task, Rate::hz(100), CoreClass::any, 80, 2000},
        {"health", task, Rate::hz(10), CoreClass::any, 30, 2000},
    };
    ExecutiveConfig config;
    config.base_period_ns = 10 * kNsPerMs;
    config.realtime_mode = RealtimeMode::flight;
    config.lock_memory = true;
    auto exec = Executive::create(config, table);
    if (!exec.ok()) return 20;
    const Status status = exec.value()->start();
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    if (runs.load() != 0) return kTaskRan;
    if (status.ok()) return kStartedAnyway;
    std::fprintf(stderr, "%s\n", status.error().message.c_str());
    return kRefused;
  });
  ASSERT_EQ(child.exit_code, kRefused) << child.stderr_text;
  const std::string& message = child.stderr_text;
  for (const char* expected :
       {"flight mode refuses to start",
        // priorities: what is missing...
        "SCHED_FIFO priority 80 refused", "RLIMIT_RTPRIO is 0", "lacks CAP_SYS_NICE",
        // ...and how to grant it
        "ulimit -r 80", "setcap cap_sys_nice+ep", "LimitRTPRIO=80",
        // one item for both groups: the highest priority's grant covers the lower one
        "needed by the rate groups at priorities 80, 30",
        // memory locking
        "mlockall", "RLIMIT_MEMLOCK is 64 KiB", "lacks CAP_IPC_LOCK", "ulimit -l unlimited", "LimitMEMLOCK=infinity"}) {
    EXPECT_NE(message.find(expected), std::string::npos) << "missing '" << expected << "' in:\n" << message;
  }
}

TEST(RealtimePermissions, DevelopmentModeRunsWithoutThemAndSaysSoOnce) {
  const ChildResult child = run_in_child([] {
    if (!drop_realtime_permissions()) return kPermissionsStillThere;
    std::atomic<int> runs{0};
    auto task = [&](TimeNs) { runs.fetch_add(1); };
    const TaskSpec table[] = {
        {"guidance", task, Rate::hz(100), CoreClass::any, 80, 2000},
        {"mapping", task, Rate::hz(50), CoreClass::any, 60, 2000},
        {"health", task, Rate::hz(100), CoreClass::any, 30, 2000},
    };
    ExecutiveConfig config;
    config.base_period_ns = 10 * kNsPerMs;
    config.realtime_mode = RealtimeMode::development;
    config.lock_memory = true;
    auto exec = Executive::create(config, table);
    if (!exec.ok()) return 20;
    const Status status = exec.value()->start();
    if (!status.ok()) return 21;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    exec.value()->stop();
    if (runs.load() < 5) return 22;
    // Missing: memory locking, and SCHED_FIFO (one item for the three groups).
    if (exec.value()->realtime_granted() || exec.value()->missing_realtime().size() != 2) return 23;
    return 0;
  });
  ASSERT_EQ(child.exit_code, 0) << child.stderr_text;
  const std::string& text = child.stderr_text;
  std::size_t notices = 0;
  for (std::size_t at = text.find("rt: development mode"); at != std::string::npos;
       at = text.find("rt: development mode", at + 1)) {
    ++notices;
  }
  EXPECT_EQ(notices, 1U) << text;
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1) << "one line:\n" << text;
  EXPECT_NE(text.find("SCHED_FIFO priority 80"), std::string::npos) << text;
  EXPECT_NE(text.find("mlockall"), std::string::npos) << text;
}

TEST(RealtimePermissions, FlightModeRefusesGroupsWhoseCoreClassHasNoCpus) {
  std::atomic<int> runs{0};
  auto task = [&](TimeNs) { runs.fetch_add(1); };
  const TaskSpec table[] = {{"mapping", task, Rate::hz(10), CoreClass::big, 60, 2000}};
  ExecutiveConfig config;
  config.realtime_mode = RealtimeMode::flight;
  config.lock_memory = false;  // this process keeps its permissions; the core map is what is missing
  auto exec = Executive::create(config, table);
  ASSERT_TRUE(exec.ok());
  const Status status = exec.value()->start();
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.error().message.find("task 'mapping' wants big cores"), std::string::npos) << status.error().message;
  EXPECT_EQ(runs.load(), 0);
}

TEST(RealtimePermissions, FlightModeStartsWhenEverythingIsGranted) {
  const ChildResult child = run_in_child([] {
    std::atomic<int> runs{0};
    auto task = [&](TimeNs) { runs.fetch_add(1); };
    const TaskSpec table[] = {{"guidance", task, Rate::hz(100), CoreClass::any, 50, 2000}};
    ExecutiveConfig config;
    config.base_period_ns = 10 * kNsPerMs;
    config.realtime_mode = RealtimeMode::flight;
    config.lock_memory = false;  // see executive_realtime_test.cpp: not under the sanitizers' shadow memory
    auto exec = Executive::create(config, table);
    if (!exec.ok()) return 20;
    const Status status = exec.value()->start();
    if (!status.ok()) {
      std::fprintf(stderr, "%s\n", status.error().message.c_str());
      return 30;  // this host does not grant SCHED_FIFO: the refusal is the correct behaviour here
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    exec.value()->stop();
    return runs.load() > 0 && exec.value()->realtime_granted() ? 0 : 21;
  });
  const bool may_schedule_fifo = has_effective_capability(CAP_SYS_NICE) || [] {
    rlimit limit{};
    getrlimit(RLIMIT_RTPRIO, &limit);
    return limit.rlim_cur >= 50;
  }();
  EXPECT_EQ(child.exit_code, may_schedule_fifo ? 0 : 30) << child.stderr_text;
}

}  // namespace
}  // namespace ballast::rt

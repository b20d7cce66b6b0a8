// The executive in real-time mode: threads, clock_nanosleep releases, overruns, slips, pinning.
// These tests assert behaviour (counts, phases, which CPU ran a task), not speed; each runs well under
// a second. They start in development mode with memory locking off: under the sanitizers mlockall would
// try to lock the sanitizer's shadow memory.
#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <thread>
#include <vector>

#include <sched.h>

#include <gtest/gtest.h>

#include "rt/executive.hpp"

namespace ballast::rt {
namespace {

using std::chrono::milliseconds;

ExecutiveConfig real_time_config(TimeNs base_period_ns) {
  ExecutiveConfig config;
  config.base_period_ns = base_period_ns;
  config.clock_mode = ClockMode::real_time;
  config.realtime_mode = RealtimeMode::development;
  config.lock_memory = false;
  config.notice = nullptr;  // tests read missing_realtime() instead
  return config;
}

std::unique_ptr<Executive> start(const ExecutiveConfig& config, std::span<const TaskSpec> table) {
  auto exec = Executive::create(config, table);
  EXPECT_TRUE(exec.ok()) << (exec.ok() ? "" : exec.error().message);
  if (!exec.ok()) return nullptr;
  const Status status = exec.value()->start();
  EXPECT_TRUE(status.ok()) << (status.ok() ? "" : status.error().message);
  return std::move(exec).value();
}

// Records the release times it is given (written by the task thread, read after stop()).
struct ReleaseLog {
  std::array<TimeNs, 1024> now_ns{};
  std::atomic<std::size_t> count{0};
  void run(TimeNs now) {
    const std::size_t i = count.load(std::memory_order_relaxed);
    if (i < now_ns.size()) now_ns[i] = now;
    count.store(i + 1, std::memory_order_release);
  }
};

TEST(ExecutiveRealTime, ReleasesAreExactMultiplesOfThePeriodWithoutDrift) {
  ReleaseLog log;
  const TaskSpec table[] = {{"log", log, Rate::hz(200), CoreClass::any, 60, 1000}};
  auto exec = start(real_time_config(5 * kNsPerMs), table);
  ASSERT_TRUE(exec);
  std::this_thread::sleep_for(milliseconds(400));
  exec->stop();
  const std::size_t n = std::min(log.count.load(), log.now_ns.size());
  ASSERT_GE(n, 40U);
  std::size_t one_period = 0;
  for (std::size_t i = 1; i < n; ++i) {
    const TimeNs step = log.now_ns[i] - log.now_ns[i - 1];
    EXPECT_EQ(step % (5 * kNsPerMs), 0) << "release " << i << " is off the 5 ms grid";
    if (step == 5 * kNsPerMs) ++one_period;
  }
  EXPECT_GE(one_period * 10, (n - 1) * 9) << "most releases follow the previous one by exactly one period";
  const TaskStatsSnapshot s = exec->task_stats(0);
  EXPECT_EQ(s.runs, log.count.load());
  std::uint64_t histogram_total = 0;
  for (auto b : s.jitter_histogram) histogram_total += b;
  EXPECT_EQ(histogram_total, s.runs);
}

struct Sleeper {
  std::chrono::microseconds duration;
  void run(TimeNs /*now*/) { std::this_thread::sleep_for(duration); }
};

TEST(ExecutiveRealTime, CountsAnOverrunForEveryRunPastItsBudget) {
  Sleeper slow{std::chrono::microseconds(3000)};  // 3 ms against a 1 ms budget, inside a 20 ms period
  std::atomic<int> quick_runs{0};
  auto quick = [&](TimeNs) { quick_runs.fetch_add(1); };
  const TaskSpec table[] = {
      {"slow", slow, Rate::hz(50), CoreClass::any, 60, 1000},
      {"quick", quick, Rate::hz(50), CoreClass::any, 60, 15'000},
  };
  auto exec = start(real_time_config(20 * kNsPerMs), table);
  ASSERT_TRUE(exec);
  std::this_thread::sleep_for(milliseconds(250));
  exec->stop();
  const TaskStatsSnapshot slow_stats = exec->task_stats(0);
  const TaskStatsSnapshot quick_stats = exec->task_stats(1);
  ASSERT_GE(slow_stats.runs, 5U);
  EXPECT_EQ(slow_stats.overruns, slow_stats.runs);
  EXPECT_GE(slow_stats.exec_min_ns, 3 * kNsPerMs);
  EXPECT_EQ(slow_stats.slips, 0U);
  EXPECT_EQ(quick_stats.overruns, 0U);
  EXPECT_GE(quick_stats.jitter_max_ns, 3 * kNsPerMs) << "quick starts after slow in the same group";
}

// Sleeps 25 ms on its third run only: that cycle misses the next two 10 ms releases.
struct OneLongRun {
  int runs = 0;
  void run(TimeNs /*now*/) {
    if (++runs == 3) std::this_thread::sleep_for(milliseconds(25));
  }
};

TEST(ExecutiveRealTime, CountsASlipWhenATaskMissesAWholePeriod) {
  OneLongRun stalling;
  ReleaseLog after;  // same group, after the stalling task
  ReleaseLog other;  // another group at the same rate
  const TaskSpec table[] = {
      {"stalling", stalling, Rate::hz(100), CoreClass::any, 60, 5000},
      {"after", after, Rate::hz(100), CoreClass::any, 60, 5000},
      {"other", other, Rate::hz(100), CoreClass::any, 70, 5000},
  };
  auto exec = start(real_time_config(10 * kNsPerMs), table);
  ASSERT_TRUE(exec);
  std::this_thread::sleep_for(milliseconds(300));
  exec->stop();
  const std::size_t group = exec->group_of_task(0);
  ASSERT_NE(group, exec->group_of_task(2));
  EXPECT_EQ(exec->task_stats(0).slips, 1U);
  EXPECT_EQ(exec->task_stats(0).overruns, 1U);
  EXPECT_EQ(exec->task_stats(1).slips, 0U) << "the slip belongs to the task that caused it";
  const GroupStatsSnapshot g = exec->group_stats(group);
  EXPECT_EQ(g.slips, 1U);
  EXPECT_GE(g.skipped_releases, 2U);
  EXPECT_LE(g.skipped_releases, 3U);
  EXPECT_GE(g.cycle_max_ns, 25 * kNsPerMs);
  // After the stall the group resumes on the original 10 ms grid, skipping the missed releases.
  ASSERT_GE(after.count.load(), 4U);
  const TimeNs gap = after.now_ns[3] - after.now_ns[2];
  EXPECT_EQ(gap % (10 * kNsPerMs), 0);
  EXPECT_GE(gap, 30 * kNsPerMs);
  EXPECT_EQ(exec->task_stats(2).slips, 0U) << "another group is not delayed by this one";
  EXPECT_EQ(exec->group_stats(exec->group_of_task(2)).slips, 0U);
}

TEST(ExecutiveRealTime, LongTaskMaySpanItsAllowedPeriodsWithoutSlipsOrDelayingOthers) {
  Sleeper planner{std::chrono::microseconds(25'000)};  // 2.5 periods of 10 ms, 4 allowed
  ReleaseLog control;
  const TaskSpec table[] = {
      {"planning", planner, Rate::hz(100), CoreClass::any, 40, 50'000, 4},
      {"control", control, Rate::hz(100), CoreClass::any, 80, 2000},
  };
  auto exec = start(real_time_config(10 * kNsPerMs), table);
  ASSERT_TRUE(exec);
  std::this_thread::sleep_for(milliseconds(300));
  exec->stop();
  const TaskStatsSnapshot p = exec->task_stats(0);
  ASSERT_GE(p.runs, 4U);
  EXPECT_EQ(p.slips, 0U);
  EXPECT_EQ(p.overruns, 0U);
  const GroupStatsSnapshot pg = exec->group_stats(exec->group_of_task(0));
  EXPECT_EQ(pg.slips, 0U);
  EXPECT_GE(pg.skipped_releases, 2 * (pg.cycles - 1)) << "each run covers the next two releases";
  EXPECT_EQ(exec->task_stats(1).slips, 0U);
  EXPECT_GE(control.count.load(), 20U);
}

TEST(ExecutiveRealTime, StatisticsReadWhileRunningAreConsistentSnapshots) {
  auto work = [](TimeNs now) {
    volatile std::uint64_t x = static_cast<std::uint64_t>(now);
    for (int i = 0; i < 200; ++i) x = x * 3 + 1;
  };
  const TaskSpec table[] = {{"work", work, Rate::hz(1000), CoreClass::any, 60, 1000}};
  auto exec = start(real_time_config(kNsPerMs), table);
  ASSERT_TRUE(exec);
  std::uint64_t last_runs = 0;
  std::uint64_t inconsistent = 0;
  const TimeNs end_ns = monotonic_now_ns() + 200 * kNsPerMs;
  std::uint64_t snapshots = 0;
  while (monotonic_now_ns() < end_ns) {
    const TaskStatsSnapshot s = exec->task_stats(0);
    ++snapshots;
    std::uint64_t histogram_total = 0;
    for (auto b : s.jitter_histogram) histogram_total += b;
    const bool consistent = s.runs >= last_runs && histogram_total == s.runs &&
                            s.exec_total_ns >= s.exec_min_ns * static_cast<TimeNs>(s.runs) &&
                            s.exec_total_ns <= s.exec_max_ns * static_cast<TimeNs>(s.runs);
    if (!consistent) ++inconsistent;
    last_runs = s.runs;
    std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
  exec->stop();
  EXPECT_EQ(inconsistent, 0U);
  EXPECT_GT(last_runs, 50U);
  EXPECT_GT(snapshots, 100U);
}

TEST(ExecutiveRealTime, PinsEachGroupToItsCoreClass) {
  if (std::thread::hardware_concurrency() < 2) GTEST_SKIP() << "needs two CPUs";
  std::atomic<int> big_wrong{0};
  std::atomic<int> little_wrong{0};
  std::atomic<int> big_runs{0};
  std::atomic<int> little_runs{0};
  auto on_big = [&](TimeNs) {
    big_runs.fetch_add(1);
    if (sched_getcpu() != 1) big_wrong.fetch_add(1);
  };
  auto on_little = [&](TimeNs) {
    little_runs.fetch_add(1);
    if (sched_getcpu() != 0) little_wrong.fetch_add(1);
  };
  const TaskSpec table[] = {
      {"on_big", on_big, Rate::hz(500), CoreClass::big, 60, 1000},
      {"on_little", on_little, Rate::hz(500), CoreClass::little, 60, 1000},
  };
  ExecutiveConfig config = real_time_config(2 * kNsPerMs);
  auto cores = build_core_map({}, CoreClassConfig{"1", "0"}, {}, "");
  ASSERT_TRUE(cores.ok());
  config.cores = *cores;
  auto exec = start(config, table);
  ASSERT_TRUE(exec);
  std::this_thread::sleep_for(milliseconds(150));
  exec->stop();
  EXPECT_GT(big_runs.load(), 20);
  EXPECT_GT(little_runs.load(), 20);
  EXPECT_EQ(big_wrong.load(), 0);
  EXPECT_EQ(little_wrong.load(), 0);
}

TEST(ExecutiveRealTime, GroupThreadsRunSchedFifoAtTheirPriorityWhenPermitted) {
  std::atomic<int> policy{-1};
  std::atomic<int> priority{-1};
  auto probe = [&](TimeNs) {
    sched_param param{};
    int p = 0;
    pthread_getschedparam(pthread_self(), &p, &param);
    policy.store(p);
    priority.store(param.sched_priority);
  };
  const TaskSpec table[] = {{"probe", probe, Rate::hz(100), CoreClass::any, 42, 1000}};
  auto exec = start(real_time_config(10 * kNsPerMs), table);
  ASSERT_TRUE(exec);
  std::this_thread::sleep_for(milliseconds(50));
  exec->stop();
  if (exec->realtime_granted()) {
    EXPECT_EQ(policy.load(), SCHED_FIFO);
    EXPECT_EQ(priority.load(), 42);
  } else {
    // Development mode without permission: it ran anyway, and says what it ran without.
    EXPECT_EQ(policy.load(), SCHED_OTHER);
    ASSERT_FALSE(exec->missing_realtime().empty());
    EXPECT_NE(exec->missing_realtime().front().find("SCHED_FIFO"), std::string::npos);
  }
}

TEST(ExecutiveRealTime, StopReturnsPromptlyEvenForASlowGroup) {
  std::atomic<int> runs{0};
  auto slow = [&](TimeNs) { runs.fetch_add(1); };
  const TaskSpec table[] = {{"one_hz", slow, Rate::hz(1), CoreClass::any, 10, 1000}};
  auto exec = start(real_time_config(kNsPerS), table);
  ASSERT_TRUE(exec);
  std::this_thread::sleep_for(milliseconds(20));
  const TimeNs before = monotonic_now_ns();
  exec->stop();
  EXPECT_LT(monotonic_now_ns() - before, 500 * kNsPerMs) << "stop() waits at most one 50 ms sleep chunk";
  EXPECT_EQ(runs.load(), 0);  // the first release (1 s after start) never came
}

TEST(ExecutiveRealTime, StartTwiceIsAnError) {
  std::atomic<int> runs{0};
  auto task = [&](TimeNs) { runs.fetch_add(1); };
  const TaskSpec table[] = {{"task", task, Rate::hz(100), CoreClass::any, 10, 1000}};
  auto exec = start(real_time_config(10 * kNsPerMs), table);
  ASSERT_TRUE(exec);
  const Status again = exec->start();
  EXPECT_FALSE(again.ok());
  exec->stop();
}

}  // namespace
}  // namespace ballast::rt

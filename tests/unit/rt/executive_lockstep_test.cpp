// The executive in lockstep mode: the contract the simulator and the end-to-end mission rely on
// (executive.hpp, "Lockstep mode").
#include <array>
#include <cstdint>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "rt/executive.hpp"
#include "rt/latest_value.hpp"
#include "rt/spsc_ring.hpp"

namespace ballast::rt {
namespace {

struct Counter {
  std::uint64_t runs = 0;
  void run(TimeNs /*now*/) { ++runs; }
};

ExecutiveConfig lockstep_config(VirtualClock& clock, TimeNs base_period_ns = 10 * kNsPerMs) {
  ExecutiveConfig config;
  config.base_period_ns = base_period_ns;
  config.clock_mode = ClockMode::lockstep;
  config.virtual_clock = &clock;
  return config;
}

std::unique_ptr<Executive> make(const ExecutiveConfig& config, std::span<const TaskSpec> table) {
  auto exec = Executive::create(config, table);
  EXPECT_TRUE(exec.ok()) << (exec.ok() ? "" : exec.error().message);
  if (!exec.ok()) return nullptr;
  EXPECT_TRUE(exec.value()->start().ok());
  return std::move(exec).value();
}

TEST(ExecutiveLockstep, HundredHertzTaskRunsExactly1000TimesAndDivisorFour250TimesIn10Seconds) {
  VirtualClock clock;
  Counter fast;
  Counter slow;
  const TaskSpec table[] = {
      {"fast", fast, Rate::hz(100), CoreClass::big, 80, 1000},
      {"slow", slow, Rate::every_ticks(4), CoreClass::little, 50, 1000},
  };
  auto exec = make(lockstep_config(clock), table);
  ASSERT_TRUE(exec);
  EXPECT_EQ(exec->advance_to(10 * kNsPerS), 1000U);
  EXPECT_EQ(fast.runs, 1000U);
  EXPECT_EQ(slow.runs, 250U);
  EXPECT_EQ(exec->ticks(), 1000U);
  EXPECT_EQ(clock.now(), 10 * kNsPerS);
  EXPECT_EQ(exec->task_stats(0).runs, 1000U);
  EXPECT_EQ(exec->task_stats(1).runs, 250U);
  EXPECT_EQ(exec->group_info(1).period_ns, 40 * kNsPerMs);
}

TEST(ExecutiveLockstep, RatesInHertzDivideA400HzBaseTick) {
  VirtualClock clock;
  Counter imu;
  Counter control;
  Counter mapping;
  const TaskSpec table[] = {
      {"imu", imu, Rate::hz(400), CoreClass::little, 90, 200},
      {"control", control, Rate::hz(100), CoreClass::big, 80, 2000},
      {"mapping", mapping, Rate::hz(20), CoreClass::big, 60, 40000},
  };
  auto exec = make(lockstep_config(clock, 2'500'000), table);
  ASSERT_TRUE(exec);
  exec->advance_to(10 * kNsPerS);
  EXPECT_EQ(imu.runs, 4000U);
  EXPECT_EQ(control.runs, 1000U);
  EXPECT_EQ(mapping.runs, 200U);
}

TEST(ExecutiveLockstep, RejectsARateThatDoesNotDivideTheBaseTick) {
  VirtualClock clock;
  Counter planner;
  const TaskSpec table[] = {{"planning", planner, Rate::hz(30), CoreClass::big, 40, 1000}};
  auto exec = Executive::create(lockstep_config(clock), table);
  ASSERT_FALSE(exec.ok());
  EXPECT_NE(exec.error().message.find("task 'planning'"), std::string::npos) << exec.error().message;
  EXPECT_NE(exec.error().message.find("30 Hz"), std::string::npos) << exec.error().message;
  EXPECT_NE(exec.error().message.find("100 Hz base tick"), std::string::npos) << exec.error().message;
}

TEST(ExecutiveLockstep, RejectsBadTableRowsNamingThem) {
  VirtualClock clock;
  Counter a;
  const auto error_of = [&](std::initializer_list<TaskSpec> rows, const ExecutiveConfig& config) {
    auto exec = Executive::create(config, std::span<const TaskSpec>(rows.begin(), rows.size()));
    return exec.ok() ? std::string("accepted") : exec.error().message;
  };
  const ExecutiveConfig config = lockstep_config(clock);
  EXPECT_NE(
      error_of({{"a", a, Rate::hz(100), CoreClass::any, 10, 100}, {"a", a, Rate::hz(50), CoreClass::any, 10, 100}},
               config)
          .find("name used twice"),
      std::string::npos);
  EXPECT_NE(error_of({{"a", a, Rate::hz(100), CoreClass::any, 10, 0}}, config).find("task 'a': budget_us"),
            std::string::npos);
  EXPECT_NE(error_of({{"a", a, Rate::hz(100), CoreClass::any, 0, 100}}, config).find("priority"), std::string::npos);
  EXPECT_NE(error_of({{"a", a, Rate::hz(100), CoreClass::any, 100, 100}}, config).find("1..99"), std::string::npos);
  EXPECT_NE(error_of({{"a", a, Rate::hz(100), CoreClass::any, 10, 100, 0}}, config).find("max_periods"),
            std::string::npos);
  EXPECT_NE(error_of({{"a", a, Rate::hz(0), CoreClass::any, 10, 100}}, config).find("rate"), std::string::npos);
  EXPECT_NE(error_of({{"", a, Rate::hz(100), CoreClass::any, 10, 100}}, config).find("name is empty"),
            std::string::npos);
  EXPECT_NE(error_of({}, config).find("empty"), std::string::npos);
  ExecutiveConfig no_clock = config;
  no_clock.virtual_clock = nullptr;
  EXPECT_NE(error_of({{"a", a, Rate::hz(100), CoreClass::any, 10, 100}}, no_clock).find("virtual_clock"),
            std::string::npos);
}

// Records (task id, now, clock) into a fixed array: the order the executive called the tasks in.
struct Trace {
  struct Entry {
    int task;
    TimeNs now_ns;
    TimeNs clock_ns;
  };
  std::array<Entry, 4096> entries{};
  std::size_t size = 0;
  const Clock* clock = nullptr;
  void add(int task, TimeNs now) {
    if (size < entries.size()) entries[size++] = Entry{task, now, clock->now()};
  }
};

struct Recorder {
  Trace* trace;
  int id;
  void run(TimeNs now) { trace->add(id, now); }
};

TEST(ExecutiveLockstep, RunsTableOrderWithinAGroupAndHigherPriorityGroupsFirst) {
  VirtualClock clock;
  Trace trace;
  trace.clock = &clock;
  Recorder a{&trace, 0};
  Recorder b{&trace, 1};
  Recorder c{&trace, 2};
  Recorder d{&trace, 3};
  Recorder e{&trace, 4};
  const TaskSpec table[] = {
      {"a", a, Rate::hz(100), CoreClass::big, 50, 100},     // group 0
      {"b", b, Rate::hz(100), CoreClass::little, 50, 100},  // group 1: same rate and priority, other core
      {"c", c, Rate::hz(50), CoreClass::big, 80, 100},      // group 2: highest priority, every 2nd tick
      {"d", d, Rate::hz(100), CoreClass::big, 50, 100},     // group 0 again, after a
      {"e", e, Rate::hz(100), CoreClass::little, 50, 100},  // group 1, after b
  };
  auto exec = make(lockstep_config(clock), table);
  ASSERT_TRUE(exec);
  ASSERT_EQ(exec->group_count(), 3U);
  EXPECT_EQ(exec->group_of_task(3), 0U);
  EXPECT_EQ(exec->group_of_task(4), 1U);
  exec->advance_to(40 * kNsPerMs);
  const std::vector<int> expected = {0, 3, 1, 4, 2, 0, 3, 1, 4, 0, 3, 1, 4, 2, 0, 3, 1, 4};
  ASSERT_EQ(trace.size, expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_EQ(trace.entries[i].task, expected[i]) << "call " << i;
  const std::vector<TimeNs> tick_of_call = {10, 10, 10, 10, 20, 20, 20, 20, 20, 30, 30, 30, 30, 40, 40, 40, 40, 40};
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(trace.entries[i].now_ns, tick_of_call[i] * kNsPerMs) << "call " << i;
    EXPECT_EQ(trace.entries[i].clock_ns, tick_of_call[i] * kNsPerMs) << "the clock reads the tick time, call " << i;
  }
}

TEST(ExecutiveLockstep, AdvanceToRunsOnlyTheTicksUpToTAndNeverGoesBack) {
  VirtualClock clock(5 * kNsPerS);
  Counter task;
  const TaskSpec table[] = {{"task", task, Rate::hz(100), CoreClass::any, 10, 100}};
  auto exec = make(lockstep_config(clock), table);
  ASSERT_TRUE(exec);
  EXPECT_EQ(exec->next_tick_ns(), 5 * kNsPerS + 10 * kNsPerMs);  // epoch = clock at start()
  EXPECT_EQ(exec->advance_to(5 * kNsPerS + 15 * kNsPerMs), 1U);
  EXPECT_EQ(clock.now(), 5 * kNsPerS + 15 * kNsPerMs);
  EXPECT_EQ(exec->advance_to(5 * kNsPerS + 20 * kNsPerMs), 1U);
  EXPECT_EQ(exec->advance_to(5 * kNsPerS + 19 * kNsPerMs), 0U);
  EXPECT_EQ(clock.now(), 5 * kNsPerS + 20 * kNsPerMs);
  EXPECT_EQ(exec->run_tick(), 5 * kNsPerS + 30 * kNsPerMs);
  EXPECT_EQ(task.runs, 3U);
}

// A small mission-shaped pipeline: a sensor task produces pseudo-random samples from a seed and `now`,
// pushes them through a ring; a filter drains the ring and publishes a state; a long-running planner
// reads the state. The bytes it writes are the "outputs".
struct Pipeline {
  SpscRing<std::uint64_t, 16> samples;
  LatestValue<std::array<std::uint64_t, 2>> state;
  std::uint64_t seed;
  std::uint64_t filter_sum = 0;
  std::vector<std::uint8_t> output;  // reserved up front

  struct Sensor {
    Pipeline* p;
    void run(TimeNs now) {
      p->seed = p->seed * 6364136223846793005ULL + 1442695040888963407ULL + static_cast<std::uint64_t>(now);
      p->samples.try_push(p->seed >> 11U);
    }
  } sensor{this};
  struct Filter {
    Pipeline* p;
    void run(TimeNs now) {
      std::uint64_t v = 0;
      while (p->samples.try_pop(v)) p->filter_sum = p->filter_sum * 31 + v;
      p->state.publish({p->filter_sum, static_cast<std::uint64_t>(now)});
    }
  } filter{this};
  struct Planner {
    Pipeline* p;
    void run(TimeNs now) {
      std::array<std::uint64_t, 2> s{};
      p->state.read(s);
      std::uint8_t bytes[24];
      std::memcpy(bytes, s.data(), 16);
      std::memcpy(bytes + 16, &now, 8);
      p->output.insert(p->output.end(), bytes, bytes + sizeof(bytes));
    }
  } planner{this};

  explicit Pipeline(std::uint64_t s) : seed(s) { output.reserve(1 << 16); }

  std::vector<TaskSpec> table() {
    return {
        {"sensor", sensor, Rate::hz(200), CoreClass::little, 90, 100},
        {"filter", filter, Rate::hz(50), CoreClass::big, 80, 500},
        {"planning", planner, Rate::hz(2), CoreClass::big, 40, 400'000, 3},
    };
  }
};

std::vector<std::uint8_t> run_pipeline(std::uint64_t seed, const std::vector<TimeNs>& steps) {
  VirtualClock clock;
  Pipeline pipeline(seed);
  const auto table = pipeline.table();
  auto exec = make(lockstep_config(clock, 5 * kNsPerMs), table);
  if (!exec) return {};
  for (TimeNs t : steps) exec->advance_to(t);
  return pipeline.output;
}

TEST(ExecutiveLockstep, SameInputsGiveIdenticalOutputsWhateverTheStepSizes) {
  const std::vector<TimeNs> one_step = {60 * kNsPerS};
  std::vector<TimeNs> ragged;
  for (TimeNs t = 0; t < 60 * kNsPerS; t += 7'300'001) ragged.push_back(t);
  ragged.push_back(60 * kNsPerS);
  const auto first = run_pipeline(42, one_step);
  const auto second = run_pipeline(42, one_step);
  const auto stepped = run_pipeline(42, ragged);
  const auto other_seed = run_pipeline(43, one_step);
  ASSERT_EQ(first.size(), 120U * 24U);  // 2 Hz for 60 s
  EXPECT_EQ(first, second);
  EXPECT_EQ(first, stepped);
  EXPECT_NE(first, other_seed);  // the outputs really depend on the inputs
}

TEST(ExecutiveLockstep, StatisticsHaveTheRealTimeShapeWithZeroJitterOverrunsAndSlips) {
  VirtualClock clock;
  struct Sleeper {
    void run(TimeNs /*now*/) { std::this_thread::sleep_for(std::chrono::microseconds(300)); }
  } sleeper;
  Counter quick;
  const TaskSpec table[] = {
      {"sleeper", sleeper, Rate::hz(100), CoreClass::big, 50, 100},  // 300 us against a 100 us budget
      {"quick", quick, Rate::hz(50), CoreClass::big, 50, 100},
  };
  auto exec = make(lockstep_config(clock), table);
  ASSERT_TRUE(exec);
  exec->advance_to(200 * kNsPerMs);
  const TaskStatsSnapshot s = exec->task_stats(0);
  EXPECT_EQ(s.runs, 20U);
  EXPECT_GE(s.exec_min_ns, 300 * kNsPerUs);  // host execution time is measured...
  EXPECT_GE(s.exec_max_ns, s.exec_min_ns);
  EXPECT_EQ(s.overruns, 0U);  // ...but budgets are judged in real time only
  EXPECT_EQ(s.slips, 0U);
  EXPECT_EQ(s.jitter_max_ns, 0);
  EXPECT_EQ(s.jitter_histogram[0], 20U);
  EXPECT_EQ(exec->group_stats(exec->group_of_task(0)).cycles, 20U);
  EXPECT_EQ(exec->group_stats(exec->group_of_task(1)).cycles, 10U);
  const std::string report = exec->report();
  EXPECT_NE(report.find("sleeper"), std::string::npos);
  EXPECT_NE(report.find("quick"), std::string::npos);
}

TEST(ExecutiveLockstep, TaskThatMaySpanPeriodsGetsAGroupOfItsOwn) {
  VirtualClock clock;
  Counter planner;
  Counter telemetry;
  const TaskSpec table[] = {
      {"planning", planner, Rate::hz(2), CoreClass::big, 40, 1'000'000, 3},
      {"telemetry", telemetry, Rate::hz(2), CoreClass::big, 40, 1000},
  };
  auto exec = make(lockstep_config(clock), table);
  ASSERT_TRUE(exec);
  EXPECT_EQ(exec->group_count(), 2U);
  EXPECT_EQ(exec->group_info(0).max_periods, 3U);
  EXPECT_EQ(exec->group_info(1).max_periods, 1U);
}

class Beacon final : public Task {
 public:
  void run(TimeNs now) override { last_ns = now; }
  TimeNs last_ns = 0;
};

TEST(ExecutiveLockstep, RunsTaskObjectsDerivedObjectsAndCallables) {
  VirtualClock clock;
  Beacon beacon;
  Counter counter;
  int lambda_runs = 0;
  auto lambda = [&](TimeNs /*now*/) { ++lambda_runs; };
  const TaskSpec table[] = {
      {"beacon", beacon, Rate::hz(10), CoreClass::any, 10, 100},
      {"counter", counter, Rate::hz(10), CoreClass::any, 10, 100},
      {"lambda", lambda, Rate::hz(10), CoreClass::any, 10, 100},
  };
  auto exec = make(lockstep_config(clock), table);
  ASSERT_TRUE(exec);
  exec->advance_to(kNsPerS);
  EXPECT_EQ(beacon.last_ns, kNsPerS);
  EXPECT_EQ(counter.runs, 10U);
  EXPECT_EQ(lambda_runs, 10);
  EXPECT_EQ(exec->find_task("lambda"), 2U);
  EXPECT_FALSE(exec->find_task("nope").has_value());
}

}  // namespace
}  // namespace ballast::rt

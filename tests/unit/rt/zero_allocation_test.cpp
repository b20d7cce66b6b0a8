// DESIGN §2 "Pre-allocated": after start-up the executive and its queues never touch the heap. The
// allocation counter (tests/support/alloc_counter.hpp) counts every operator new on every thread.
#include <array>
#include <chrono>
#include <cstdint>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "rt/executive.hpp"
#include "rt/latest_value.hpp"
#include "rt/pool.hpp"
#include "rt/spsc_ring.hpp"
#include "support/alloc_counter.hpp"

namespace ballast::rt {
namespace {

struct Scan {
  std::uint64_t frame = 0;
  std::vector<std::uint32_t> range_mm;
};

// Driver → mapping → guidance → telemetry, the shape of the flight program's data flow.
struct Stack {
  Pool<Scan, 4> scans;
  SpscRing<PoolHandle, 4> scan_ring;
  LatestValue<std::array<double, 4>> pose;
  SpscRing<std::uint64_t, 64> telemetry_ring;
  std::uint64_t frames = 0;
  std::uint64_t drops = 0;
  std::uint64_t integrated = 0;
  std::uint64_t published = 0;

  struct Driver {
    Stack* s;
    void run(TimeNs now) {
      auto handle = s->scans.acquire();
      if (!handle) {
        ++s->drops;
        return;
      }
      Scan& scan = s->scans[*handle];
      scan.frame = ++s->frames;
      for (std::size_t i = 0; i < scan.range_mm.size(); ++i)
        scan.range_mm[i] = static_cast<std::uint32_t>(now + static_cast<TimeNs>(i));
      if (!s->scan_ring.try_push(*handle)) s->scans.release(*handle);
    }
  } driver{this};
  struct Mapping {
    Stack* s;
    void run(TimeNs /*now*/) {
      PoolHandle handle;
      while (s->scan_ring.try_pop(handle)) {
        s->integrated += s->scans[handle].range_mm[7];
        s->scans.release(handle);
      }
      s->pose.publish({static_cast<double>(s->integrated % 1000), 1.0, 2.0, 3.0});
    }
  } mapping{this};
  struct Guidance {
    Stack* s;
    void run(TimeNs now) {
      std::array<double, 4> p{};
      s->pose.read(p);
      s->telemetry_ring.try_push(static_cast<std::uint64_t>(p[0]) + static_cast<std::uint64_t>(now));
    }
  } guidance{this};
  struct Telemetry {
    Stack* s;
    void run(TimeNs /*now*/) {
      std::uint64_t v = 0;
      while (s->telemetry_ring.try_pop(v)) ++s->published;
    }
  } telemetry{this};

  Stack() {
    scans.prepare_each([](Scan& scan) { scan.range_mm.assign(64 * 16, 0); });
  }
  std::vector<TaskSpec> table() {
    return {
        {"lidar", driver, Rate::hz(20), CoreClass::little, 90, 500},
        {"mapping", mapping, Rate::hz(20), CoreClass::big, 70, 5000},
        {"guidance", guidance, Rate::hz(100), CoreClass::big, 80, 500},
        {"telemetry", telemetry, Rate::hz(10), CoreClass::little, 30, 500},
    };
  }
};

TEST(ZeroAllocation, LockstepStackDoesNotAllocateAfterStartUp) {
  Stack stack;
  const auto table = stack.table();
  VirtualClock clock;
  ExecutiveConfig config;
  config.clock_mode = ClockMode::lockstep;
  config.virtual_clock = &clock;
  auto exec = Executive::create(config, table);
  ASSERT_TRUE(exec.ok());
  ASSERT_TRUE(exec.value()->start().ok());

  test::AllocationWindow window;
  exec.value()->advance_to(100 * kNsPerS);  // 10,000 base ticks
  TaskStatsSnapshot stats{};
  for (std::size_t i = 0; i < exec.value()->task_count(); ++i) stats = exec.value()->task_stats(i);
  const std::uint64_t allocations = window.allocations();

  EXPECT_EQ(allocations, 0U);
  EXPECT_EQ(exec.value()->ticks(), 10'000U);
  EXPECT_EQ(stack.frames, 2000U);
  EXPECT_GT(stack.integrated, 0U);
  EXPECT_EQ(stack.published, 10'000U);
  EXPECT_EQ(stats.runs, 1000U);
}

TEST(ZeroAllocation, RealTimeExecutiveDoesNotAllocateAfterStart) {
  Stack stack;
  const auto table = stack.table();
  ExecutiveConfig config;
  config.base_period_ns = 10 * kNsPerMs;
  config.realtime_mode = RealtimeMode::development;
  config.lock_memory = false;  // not under the sanitizers' shadow memory
  config.notice = nullptr;
  auto exec = Executive::create(config, table);
  ASSERT_TRUE(exec.ok());
  ASSERT_TRUE(exec.value()->start().ok());

  test::AllocationWindow window;
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  std::uint64_t runs = 0;
  for (std::size_t i = 0; i < exec.value()->task_count(); ++i) runs += exec.value()->task_stats(i).runs;
  for (std::size_t g = 0; g < exec.value()->group_count(); ++g) runs += exec.value()->group_stats(g).cycles * 0;
  const std::uint64_t allocations = window.allocations();
  exec.value()->stop();

  EXPECT_EQ(allocations, 0U);
  EXPECT_GT(runs, 30U);
  EXPECT_GT(stack.published, 0U);
}

}  // namespace
}  // namespace ballast::rt

// The flight stack in-process, in lockstep with the bench of fc_rig.hpp on one virtual clock (the same
// object ballast-fc runs in real time): after start-up, the driver, mapping and guidance tasks run for
// seconds of flight — packets received, scans deskewed and integrated, setpoints streamed, a path
// followed — without one heap allocation (DESIGN §2 "Pre-allocated").
#include <atomic>
#include <chrono>
#include <thread>

#include <gtest/gtest.h>

#include "config/config.hpp"
#include "fc/flight_config.hpp"
#include "fc/flight_stack.hpp"
#include "fc_rig.hpp"
#include "support/alloc_counter.hpp"
#include "support/paths.hpp"

namespace ballast::fc {
namespace {

namespace ap = drivers::autopilot;

struct LockstepRig {
  test::TempDir dir{"fc-lockstep"};
  test_rig::Bench bench;
  rt::VirtualClock clock{1'000 * kNsPerS};
  std::unique_ptr<FlightStack> stack;

  void open(double snapshot_period_s) {
    bench.open();
    test_rig::ConfigOptions o;
    o.data_dir = (dir.path() / "data").string();
    o.vn100_device = bench.vn100_device;
    o.px4_port = bench.px4_port();
    o.snapshot_period_s = snapshot_period_s;
    auto document = config::Document::parse(test_rig::config_text(o), "lockstep.yaml");
    ASSERT_TRUE(document.ok()) << document.error().message;
    auto config = parse_flight_config(*document);
    ASSERT_TRUE(config.ok()) << config.error().message;
    StackOptions options;
    options.clock_mode = rt::ClockMode::lockstep;
    options.virtual_clock = &clock;
    // create() configures the VN-100 and waits for its echo: the sensor answers from a helper thread.
    std::atomic<bool> created{false};
    std::thread sensor([&] {
      while (!created.load()) {
        bench.vn100->service_commands();
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    });
    auto made = FlightStack::create(*config, options);
    created.store(true);
    sensor.join();
    ASSERT_TRUE(made.ok()) << made.error().message;
    stack = std::move(made.value());
    bench.set_lidar_port(stack->lidar_port());
    ASSERT_TRUE(stack->start().ok());
  }

  // Runs the bench and the stack tick by tick for `duration_ns` of virtual time.
  void run_for(TimeNs duration_ns) {
    rt::Executive& exec = stack->executive();
    const TimeNs end = exec.next_tick_ns() + duration_ns;
    while (exec.next_tick_ns() <= end) {
      const TimeNs tick = exec.next_tick_ns();
      // The world up to the tick: packets, IMU bytes, autopilot messages. pty bytes reach the other end
      // through the kernel's tty work queue, not synchronously: give it a moment after an IMU packet.
      if (bench.step(tick)) std::this_thread::sleep_for(std::chrono::microseconds(20));
      (void)exec.run_tick();
    }
  }
};

TEST(FcLockstep, DriverMappingAndGuidanceTasksDoNotAllocateAfterStartUp) {
  LockstepRig rig;
  rig.open(/*snapshot_period_s=*/0.0);  // the logger writes only at stop: it is the one task that may allocate
  ASSERT_TRUE(rig.stack);
  // Warm-up: the autopilot reaches offboard, the first scans are mapped.
  rig.run_for(4 * kNsPerS);
  ASSERT_EQ(rig.stack->autopilot_phase(), ap::OffboardPhase::kActive);
  const FlightCounters before = rig.stack->counters();
  ASSERT_GT(before.scans_integrated, 0U);

  mission::Path path;
  // Straight ahead (north, the way the vehicle faces): 1 m, stopping at the end.
  for (const auto& p : {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0.5, 1), Eigen::Vector3d(0, 1.0, 1)}) {
    mission::Waypoint w;
    w.position_enu_m = p;
    path.push_back(w);
  }
  path.back().stop = true;
  ASSERT_TRUE(rig.stack->submit_path(path));  // the copy into guidance's storage is set-up, outside the window

  test::AllocationWindow window;
  rig.run_for(3 * kNsPerS);
  const std::uint64_t allocations = window.allocations();
  const FlightCounters after = rig.stack->counters();
  EXPECT_EQ(allocations, 0U) << window.bytes() << " bytes allocated by the tasks (or the bench)";
  // ... while they did real work.
  EXPECT_GE(after.scans_integrated - before.scans_integrated, 25U) << "10 Hz for 3 s";
  EXPECT_GE(after.scans_deskewed_with_imu - before.scans_deskewed_with_imu, 20U);
  EXPECT_GE(after.gyro_samples - before.gyro_samples, 400U) << "200 Hz for 3 s";
  EXPECT_GE(after.odometry_samples - before.odometry_samples, 100U) << "50 Hz for 3 s";
  EXPECT_GE(after.setpoints_published - before.setpoints_published, 140U) << "50 Hz for 3 s";
  EXPECT_EQ(after.paths_started, 1U);
  EXPECT_EQ(after.paths_completed, 1U) << "1 m at up to 1 m/s";
  EXPECT_EQ(after.scans_rejected, 0U);
  EXPECT_EQ(after.failsafe_holds, 0U);
  EXPECT_NEAR((rig.bench.position_enu - Eigen::Vector3d(0.0, 1.0, 1.0)).norm(), 0.0, 0.02);

  // The task statistics are there for every scheduled task.
  const rt::Executive& exec = rig.stack->executive();
  for (std::size_t i = 0; i < exec.task_count(); ++i) EXPECT_GT(exec.task_stats(i).runs, 0U) << exec.task_name(i);
  ASSERT_TRUE(rig.stack->stop().ok());
  EXPECT_TRUE(std::filesystem::exists(rig.dir.path() / "data" / "map.bt"));
}

TEST(FcLockstep, SilentLidarMakesGuidanceHoldInsteadOfFlyingThePath) {
  LockstepRig rig;
  rig.open(0.0);
  ASSERT_TRUE(rig.stack);
  rig.run_for(3 * kNsPerS);
  ASSERT_EQ(rig.stack->autopilot_phase(), ap::OffboardPhase::kActive);
  mission::Path path(4);  // 9.5 m: longer than the vehicle flies before the silence is noticed
  path[0].position_enu_m = {0, 0, 1};
  path[1].position_enu_m = {2.5, 0, 1};
  path[2].position_enu_m = {2.5, -2.0, 1};
  path[3].position_enu_m = {-2.5, -2.0, 1};
  ASSERT_TRUE(rig.stack->submit_path(path));
  rig.run_for(300 * kNsPerMs);  // on its way
  ASSERT_EQ(rig.stack->counters().paths_started, 1U);
  const Eigen::Vector3d moving = rig.bench.position_enu;
  EXPECT_GT(moving.x(), 0.01);

  rig.bench.lidar_destination.reset();  // the LiDAR goes silent (cable, sensor fault)
  // > silence_timeout_s (2 s) after the last scan, which the driver may still flush ~200 ms of host time
  // (several virtual seconds at lockstep speed) after the last packet.
  rig.run_for(6 * kNsPerS);
  const FlightCounters c = rig.stack->counters();
  EXPECT_EQ(c.lidar_silent_events, 1U);
  EXPECT_EQ(c.failsafe_holds, 1U);
  EXPECT_EQ(c.paths_completed, 0U);
  EXPECT_GT((rig.bench.position_enu - path.back().position_enu_m).norm(), 1.0)
      << "guidance held instead of finishing the path blind";
  const Eigen::Vector3d held = rig.bench.position_enu;
  rig.run_for(kNsPerS);
  EXPECT_NEAR((rig.bench.position_enu - held).norm(), 0.0, 1e-3) << "and stays held";
}

}  // namespace
}  // namespace ballast::fc

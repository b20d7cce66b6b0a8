// `ballast-sim serve` → the flight computer's MAVLink session over real UDP: the session runs PX4's
// offboard sequence against the served autopilot (heartbeats, setpoint stream, OFFBOARD, arm), streams a
// setpoint 1.2 m away, and the simulated vehicle flies there; what the session reads back (position,
// attitude, battery) is the simulator's truth.
#include <cmath>
#include <thread>

#include <gtest/gtest.h>

#include "drivers/autopilot/autopilot_session.hpp"
#include "drivers/autopilot/byte_link.hpp"
#include "drivers/io/clock.hpp"
#include "serve_rig.hpp"

namespace ballast::test {
namespace {

namespace ap = drivers::autopilot;

TEST(ServeMavlink, OffboardSetpointsFlyTheSimulatedVehicle) {
  sim::ServeConfig config = quiet_config();
  sim::ServeMavlink m;
  m.bind_address = "127.0.0.1";
  m.port = 0;
  config.mavlink = m;
  config.speed = 2.0;  // simulated time runs twice as fast: the flight takes half the wall time
  RecordingObserver truth(64, 1024);
  auto server = sim::WireServer::create(box_scenario(), config, &truth);
  ASSERT_TRUE(server.ok()) << server.error().message;
  ASSERT_GT(server.value()->mavlink_port(), 0);

  auto remote = drivers::io::ipv4_address("127.0.0.1", server.value()->mavlink_port());
  ASSERT_TRUE(remote.ok());
  auto link = ap::UdpByteLink::open("127.0.0.1", 0, remote.value());
  ASSERT_TRUE(link.ok()) << link.error().message;
  ap::AutopilotSession session(ap::SessionConfig{}, link.value());
  const Eigen::Vector3d start(2.0, 1.5, 1.2);
  const Eigen::Vector3d target(2.8, 1.0, 1.6);  // 1.03 m away, inside the box
  ap::PositionSetpointEnu sp;
  sp.position_enu_m = target;
  sp.yaw_enu_rad = 0.8;
  session.set_setpoint(sp);
  session.request_offboard();

  {
    ServerThread thread(*server.value());
    // Until 3 s of simulated flight after the switch (1.5 s of wall time at speed 2 when the machine keeps
    // up; a sanitizer build or a loaded machine serves slower, so the wall time is only a cap).
    const TimeNs t0 = drivers::io::monotonic_now_ns();
    TimeNs active_sim_ns = -1;
    for (;;) {
      const TimeNs now = drivers::io::monotonic_now_ns();
      session.step(now);
      if (active_sim_ns < 0 && session.phase() == ap::OffboardPhase::kActive) active_sim_ns = truth.last_tick_ns();
      if (session.phase() == ap::OffboardPhase::kFailed) break;
      if (active_sim_ns >= 0 && truth.last_tick_ns() - active_sim_ns > 3 * kNsPerS) break;
      if (now - t0 > 60 * kNsPerS) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ASSERT_EQ(session.phase(), ap::OffboardPhase::kActive) << session.failure();
    thread.stop();
    // Telemetry still in flight.
    for (int i = 0; i < 10; ++i) {
      session.step(drivers::io::monotonic_now_ns());
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }
  const hil::Px4Emulator& px4 = *server.value()->autopilot();
  EXPECT_TRUE(px4.armed());
  EXPECT_TRUE(px4.offboard());
  const sim::ServeStats& st = server.value()->stats();
  EXPECT_GT(st.setpoints_applied, 10U);
  EXPECT_EQ(st.setpoints_refused, 0U);

  // The vehicle flew to the setpoint (it started 1.03 m away).
  const sim::VehicleState v = truth.vehicle();
  EXPECT_LT((v.pose.position - target).norm(), 0.1) << "truth " << v.pose.position.transpose();
  EXPECT_GT((v.pose.position - start).norm(), 0.9);
  EXPECT_NEAR(v.pose.yaw_rad(), 0.8, 0.05);

  // What the session read over MAVLink is the simulator's truth (ENU back from NED). LOCAL_POSITION_NED
  // comes at 50 Hz: the last one is at most 20 ms of (slow, near-target) flight old.
  const ap::VehicleState& reported = session.vehicle();
  EXPECT_TRUE(reported.armed);
  EXPECT_TRUE(reported.offboard);
  EXPECT_LT((reported.position_enu_m - v.pose.position).norm(), 0.02);
  EXPECT_LT(reported.orientation_enu_flu.angularDistance(v.pose.orientation), 0.02);
  // Battery: the simulator's model through BATTERY_STATUS (mV, cA, %).
  const auto& model = server.value()->simulator().battery();
  EXPECT_NEAR(reported.battery.voltage_v, model.voltage_v(), 0.01);
  EXPECT_NEAR(reported.battery.remaining_pct, 100.0 * model.remaining_fraction(), 1.0);
  EXPECT_GT(reported.battery.current_a, 1.0) << "hover draws current";
}

// Setpoints streamed without OFFBOARD do not move the vehicle: PX4 holds.
TEST(ServeMavlink, VehicleHoldsUntilOffboardAndArmed) {
  sim::ServeConfig config = quiet_config();
  sim::ServeMavlink m;
  m.bind_address = "127.0.0.1";
  m.port = 0;
  config.mavlink = m;
  config.speed = 2.0;
  RecordingObserver truth(64, 1024);
  auto server = sim::WireServer::create(box_scenario(), config, &truth);
  ASSERT_TRUE(server.ok()) << server.error().message;
  auto remote = drivers::io::ipv4_address("127.0.0.1", server.value()->mavlink_port());
  auto link = ap::UdpByteLink::open("127.0.0.1", 0, remote.value());
  ASSERT_TRUE(link.ok());
  ap::AutopilotSession session(ap::SessionConfig{}, link.value());
  ap::PositionSetpointEnu sp;
  sp.position_enu_m = Eigen::Vector3d(3.0, 2.0, 2.0);
  session.set_setpoint(sp);  // streamed, but offboard never requested
  {
    ServerThread thread(*server.value());
    // 1.5 s of simulated time (0.75 s of wall time at speed 2): past the autopilot's second heartbeat (the
    // first went out before the session's first datagram told it where to send).
    const TimeNs t0 = drivers::io::monotonic_now_ns();
    while (truth.last_tick_ns() < 1500 * kNsPerMs && drivers::io::monotonic_now_ns() - t0 < 60 * kNsPerS) {
      session.step(drivers::io::monotonic_now_ns());
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  EXPECT_GT(server.value()->autopilot()->setpoints_received(), 5U);
  EXPECT_EQ(server.value()->stats().setpoints_applied, 0U);
  EXPECT_LT((truth.vehicle().pose.position - Eigen::Vector3d(2.0, 1.5, 1.2)).norm(), 0.01);
  EXPECT_TRUE(session.link_alive(drivers::io::monotonic_now_ns())) << "the autopilot's heartbeat arrived";
}

}  // namespace
}  // namespace ballast::test

// The autopilot session against the PX4-like emulator over real UDP sockets on the loopback interface
// (the SITL/HIL wiring), and over a pty (the TELEM UART path), on a virtual clock: offboard sequence,
// retries, setpoints arriving in NED, vehicle state coming back in ENU, external odometry, failsafe.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "core/frames.hpp"
#include "drivers/autopilot/autopilot_session.hpp"
#include "drivers/io/pty.hpp"
#include "hil/px4_emulator.hpp"
#include "support/alloc_counter.hpp"

namespace ballast::drivers::autopilot {
namespace {

namespace ml = mavlink;

struct UdpRig {
  std::optional<UdpByteLink> fc_link;
  std::optional<UdpByteLink> ap_link;
  std::unique_ptr<AutopilotSession> session;
  std::unique_ptr<hil::Px4Emulator> px4;

  void open(const SessionConfig& sc, const hil::Px4EmulatorConfig& pc) {
    auto ap = UdpByteLink::open("127.0.0.1", 0);  // the autopilot answers whoever talks to it
    ASSERT_TRUE(ap.ok()) << ap.error().message;
    auto remote = io::ipv4_address("127.0.0.1", ap->local_port());
    ASSERT_TRUE(remote.ok());
    auto fc = UdpByteLink::open("127.0.0.1", 0, *remote);
    ASSERT_TRUE(fc.ok()) << fc.error().message;
    ap_link.emplace(std::move(ap.value()));
    fc_link.emplace(std::move(fc.value()));
    session = std::make_unique<AutopilotSession>(sc, *fc_link);
    px4 = std::make_unique<hil::Px4Emulator>(pc, *ap_link);
  }

  // Runs both ends on a shared virtual clock, 10 ms per step, until `done` or `limit_ns`.
  template <class Done>
  TimeNs run(TimeNs& now_ns, TimeNs limit_ns, Done done) {
    const TimeNs end = now_ns + limit_ns;
    while (now_ns < end && !done()) {
      session->step(now_ns);
      px4->step(now_ns);
      now_ns += 10 * kNsPerMs;
    }
    return now_ns;
  }
};

PositionSetpointEnu hover_at(double x, double y, double z, double yaw) {
  PositionSetpointEnu sp;
  sp.position_enu_m = {x, y, z};
  sp.yaw_enu_rad = yaw;
  return sp;
}

TEST(AutopilotOffboard, SequenceReachesOffboardArmedAfterTheSetpointWarmup) {
  UdpRig rig;
  rig.open(SessionConfig{}, hil::Px4EmulatorConfig{});
  ASSERT_TRUE(rig.session);
  rig.session->set_setpoint(hover_at(1.0, 2.0, 1.5, 0.0));
  rig.session->request_offboard();
  TimeNs now = 1'000 * kNsPerS;
  rig.run(now, 10 * kNsPerS, [&] { return rig.session->phase() == OffboardPhase::kActive; });
  ASSERT_EQ(rig.session->phase(), OffboardPhase::kActive) << rig.session->failure();
  EXPECT_TRUE(rig.px4->armed());
  EXPECT_TRUE(rig.px4->offboard());
  EXPECT_EQ(rig.px4->offboard_rejections(), 0U) << "the session must warm up before asking";
  // PX4 needs > 2 Hz for ≥ 1 s before the switch: at least 20 setpoints at 20 Hz went out first.
  EXPECT_GE(rig.px4->setpoints_received(), 20U);
  rig.run(now, 2 * kNsPerS, [] { return false; });  // the next heartbeat reports the new state
  EXPECT_TRUE(rig.session->vehicle().armed);
  EXPECT_TRUE(rig.session->vehicle().offboard);
  EXPECT_TRUE(rig.session->link_alive(now));
}

TEST(AutopilotOffboard, EnuSetpointArrivesAsNed) {
  UdpRig rig;
  rig.open(SessionConfig{}, hil::Px4EmulatorConfig{});
  ASSERT_TRUE(rig.session);
  // 1 m east, 2 m north, 1.5 m up, facing north (ENU yaw π/2) → NED (2, 1, −1.5), yaw 0.
  rig.session->set_setpoint(hover_at(1.0, 2.0, 1.5, std::numbers::pi / 2));
  TimeNs now = 0;
  rig.run(now, kNsPerS, [&] { return rig.px4->last_setpoint().has_value(); });
  ASSERT_TRUE(rig.px4->last_setpoint().has_value());
  const auto& sp = *rig.px4->last_setpoint();
  EXPECT_FLOAT_EQ(sp.x, 2.0F);
  EXPECT_FLOAT_EQ(sp.y, 1.0F);
  EXPECT_FLOAT_EQ(sp.z, -1.5F);
  EXPECT_NEAR(sp.yaw, 0.0F, 1e-6F);
  EXPECT_EQ(sp.coordinate_frame, ml::kFrameLocalNed);
  EXPECT_EQ(sp.type_mask, ml::kIgnoreVelocity | ml::kIgnoreAcceleration | ml::kIgnoreYawRate);
  // With a velocity feed-forward, velocity is no longer ignored and is converted too.
  PositionSetpointEnu with_v = hover_at(0, 0, 1, 0);
  with_v.velocity_enu_mps = Eigen::Vector3d(0.5, 0.0, 0.1);  // east, up
  rig.session->set_setpoint(with_v);
  rig.run(now, 200 * kNsPerMs, [] { return false; });
  EXPECT_FLOAT_EQ(rig.px4->last_setpoint()->vy, 0.5F);
  EXPECT_FLOAT_EQ(rig.px4->last_setpoint()->vz, -0.1F);
  EXPECT_EQ(rig.px4->last_setpoint()->type_mask & ml::kIgnoreVelocity, 0);
  // With acceleration and yaw-rate feed-forward (guidance's corner arcs and turns), those bits clear too.
  PositionSetpointEnu with_ff = with_v;
  with_ff.acceleration_enu_mps2 = Eigen::Vector3d(0.0, 1.0, -0.5);  // north, down
  with_ff.yaw_rate_enu_radps = 0.4;                                 // turning left
  rig.session->set_setpoint(with_ff);
  rig.run(now, 200 * kNsPerMs, [] { return false; });
  const auto& got = *rig.px4->last_setpoint();
  EXPECT_FLOAT_EQ(got.afx, 1.0F);
  EXPECT_FLOAT_EQ(got.afz, 0.5F);
  EXPECT_FLOAT_EQ(got.yaw_rate, -0.4F);
  EXPECT_EQ(got.type_mask & (ml::kIgnoreAcceleration | ml::kIgnoreYawRate), 0);
  EXPECT_EQ(got.type_mask & ml::kIgnoreVelocity, 0);
}

TEST(AutopilotOffboard, VehicleStateComesBackInEnuFlu) {
  UdpRig rig;
  rig.open(SessionConfig{}, hil::Px4EmulatorConfig{});
  ASSERT_TRUE(rig.session);
  hil::Px4VehicleNed v;
  v.position_ned_m = {3.0, -1.0, -2.0};    // 3 m north, 1 m west, 2 m up
  v.velocity_ned_mps = {0.5, 0.0, -0.25};  // north, climbing
  // Facing east (NED yaw +π/2), nose 0.1 rad up.
  v.orientation_ned_frd = Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()) *
                          Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitY());
  v.angular_velocity_frd_radps = {0.0, 0.0, 0.2};  // yawing right
  v.battery_voltage_v = 15.8;
  v.battery_current_a = 11.0;
  v.battery_remaining_pct = 64;
  v.landed = false;
  rig.px4->set_vehicle(v);
  TimeNs now = 0;
  rig.run(now, 1500 * kNsPerMs, [] { return false; });
  const VehicleState& s = rig.session->vehicle();
  EXPECT_NEAR((s.position_enu_m - Eigen::Vector3d(-1.0, 3.0, 2.0)).norm(), 0.0, 1e-6);
  EXPECT_NEAR((s.velocity_enu_mps - Eigen::Vector3d(0.0, 0.5, 0.25)).norm(), 0.0, 1e-6);
  const Eigen::Vector3d forward = s.orientation_enu_flu * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(forward.x(), std::cos(0.1), 1e-5) << "facing east";
  EXPECT_NEAR(forward.z(), std::sin(0.1), 1e-5) << "nose up";
  EXPECT_NEAR(s.angular_velocity_flu_radps.z(), -0.2, 1e-6) << "yawing right is negative about up";
  EXPECT_NEAR(s.battery.voltage_v, 15.8, 1e-9);
  EXPECT_NEAR(s.battery.current_a, 11.0, 1e-9);
  EXPECT_EQ(s.battery.remaining_pct, 64);
  EXPECT_EQ(s.landed_state, 2);
  EXPECT_EQ(rig.session->parser_stats().bad_crc, 0U);
}

TEST(AutopilotOffboard, ExternalPoseIsSentAsNedOdometry) {
  SessionConfig sc;
  sc.send_odometry = true;
  UdpRig rig;
  rig.open(sc, hil::Px4EmulatorConfig{});
  ASSERT_TRUE(rig.session);
  Pose pose = Pose::from_position_yaw({1.0, 2.0, 3.0}, 0.0);  // facing east
  Twist twist;
  twist.linear = {1.0, 0.0, 0.0};  // moving east = forward
  rig.session->set_external_pose(pose, twist, 5 * kNsPerS);
  TimeNs now = 0;
  rig.run(now, kNsPerS, [&] { return rig.px4->last_external_odometry().has_value(); });
  ASSERT_TRUE(rig.px4->last_external_odometry().has_value());
  const auto& od = *rig.px4->last_external_odometry();
  EXPECT_EQ(od.time_usec, 5'000'000U);
  EXPECT_FLOAT_EQ(od.x, 2.0F);
  EXPECT_FLOAT_EQ(od.y, 1.0F);
  EXPECT_FLOAT_EQ(od.z, -3.0F);
  EXPECT_EQ(od.frame_id, ml::kFrameLocalNed);
  EXPECT_EQ(od.child_frame_id, ml::kFrameBodyFrd);
  EXPECT_NEAR(od.vx, 1.0F, 1e-6F) << "body-frame velocity: forward";
  EXPECT_NEAR(od.vy, 0.0F, 1e-6F);
  const Eigen::Quaterniond q(od.q[0], od.q[1], od.q[2], od.q[3]);
  EXPECT_NEAR(
      frames::yaw_ned_to_enu(std::atan2((q * Eigen::Vector3d::UnitX()).y(), (q * Eigen::Vector3d::UnitX()).x())), 0.0,
      1e-6);
  EXPECT_TRUE(std::isnan(od.pose_covariance[0])) << "covariance unknown";
}

TEST(AutopilotOffboard, UnansweredCommandsAreRetriedWithIncreasingConfirmation) {
  hil::Px4EmulatorConfig pc;
  pc.ignore_first_commands = 2;
  UdpRig rig;
  rig.open(SessionConfig{}, pc);
  ASSERT_TRUE(rig.session);
  rig.session->set_setpoint(hover_at(0, 0, 1, 0));
  rig.session->request_offboard();
  TimeNs now = 0;
  rig.run(now, 10 * kNsPerS, [&] { return rig.session->phase() == OffboardPhase::kActive; });
  ASSERT_EQ(rig.session->phase(), OffboardPhase::kActive) << rig.session->failure();
  EXPECT_EQ(rig.px4->commands_received(), 4U) << "mode ×3 (two lost), arm ×1";
  EXPECT_EQ(rig.session->stats().commands_sent, 4U);
}

TEST(AutopilotOffboard, TooShortWarmupIsRejectedThenRetriedUntilAccepted) {
  SessionConfig sc;
  sc.offboard_warmup_ns = 200 * kNsPerMs;  // less than PX4's 1 s
  sc.command_timeout_ns = 200 * kNsPerMs;
  sc.command_attempts = 8;  // rejected at 0.2, 0.4, 0.6, 0.8 s; accepted once the stream is 1 s old
  UdpRig rig;
  rig.open(sc, hil::Px4EmulatorConfig{});
  ASSERT_TRUE(rig.session);
  rig.session->set_setpoint(hover_at(0, 0, 1, 0));
  rig.session->request_offboard();
  TimeNs now = 0;
  rig.run(now, 10 * kNsPerS, [&] {
    const auto p = rig.session->phase();
    return p == OffboardPhase::kActive || p == OffboardPhase::kFailed;
  });
  EXPECT_EQ(rig.session->phase(), OffboardPhase::kActive) << rig.session->failure();
  EXPECT_GE(rig.px4->offboard_rejections(), 1U);
}

TEST(AutopilotOffboard, SilentAutopilotFailsAfterTheAttempts) {
  hil::Px4EmulatorConfig pc;
  pc.ignore_first_commands = 1000;
  SessionConfig sc;
  sc.command_attempts = 3;
  UdpRig rig;
  rig.open(sc, pc);
  ASSERT_TRUE(rig.session);
  rig.session->set_setpoint(hover_at(0, 0, 1, 0));
  rig.session->request_offboard();
  TimeNs now = 0;
  rig.run(now, 10 * kNsPerS, [&] { return rig.session->phase() == OffboardPhase::kFailed; });
  ASSERT_EQ(rig.session->phase(), OffboardPhase::kFailed);
  EXPECT_STREQ(rig.session->failure(), "no accepting ACK for OFFBOARD mode after all attempts");
  EXPECT_EQ(rig.px4->commands_received(), 3U);
}

TEST(AutopilotOffboard, StoppedSetpointsMakeTheAutopilotHoldAndTheSessionSeesIt) {
  UdpRig rig;
  rig.open(SessionConfig{}, hil::Px4EmulatorConfig{});
  ASSERT_TRUE(rig.session);
  rig.session->set_setpoint(hover_at(0, 0, 1, 0));
  rig.session->request_offboard();
  TimeNs now = 0;
  rig.run(now, 10 * kNsPerS, [&] { return rig.session->phase() == OffboardPhase::kActive; });
  ASSERT_TRUE(rig.px4->offboard());
  // The flight computer goes quiet (task stalled): only the autopilot runs.
  for (int i = 0; i < 100; ++i, now += 10 * kNsPerMs) rig.px4->step(now);
  EXPECT_FALSE(rig.px4->offboard());
  EXPECT_EQ(rig.px4->offboard_losses(), 1U);
  rig.run(now, 1500 * kNsPerMs, [] { return false; });
  EXPECT_FALSE(rig.session->vehicle().offboard);
  EXPECT_GE(rig.session->vehicle().status_texts, 1U);
  EXPECT_STREQ(rig.session->vehicle().last_status_text.data(), "Offboard lost: holding");
}

TEST(AutopilotOffboard, SteadyStateDoesNotAllocate) {
  SessionConfig sc;
  sc.send_odometry = true;
  UdpRig rig;
  rig.open(sc, hil::Px4EmulatorConfig{});
  ASSERT_TRUE(rig.session);
  rig.session->set_setpoint(hover_at(0, 0, 1, 0));
  rig.session->set_external_pose(Pose{}, Twist{}, 0);
  rig.session->request_offboard();
  TimeNs now = 0;
  rig.run(now, 10 * kNsPerS, [&] { return rig.session->phase() == OffboardPhase::kActive; });
  test::AllocationWindow window;
  for (int i = 0; i < 500; ++i, now += 10 * kNsPerMs) {
    rig.session->set_setpoint(hover_at(0.001 * i, 0, 1, 0));
    rig.session->set_external_pose(Pose::from_position_yaw({0.001 * i, 0, 1}, 0), Twist{}, now);
    rig.session->step(now);
    rig.px4->step(now);
  }
  EXPECT_EQ(window.allocations(), 0U);
  EXPECT_TRUE(rig.px4->offboard());
}

TEST(AutopilotOffboard, SessionRunsOverASerialLink) {
  auto pty = io::open_pty();
  ASSERT_TRUE(pty.ok()) << pty.error().message;
  auto fc_port = io::SerialPort::open(pty->slave_name, 921600);
  ASSERT_TRUE(fc_port.ok()) << fc_port.error().message;
  auto ap_port = io::SerialPort::adopt(std::move(pty->master), "pty-master", 921600);
  ASSERT_TRUE(ap_port.ok()) << ap_port.error().message;
  SerialByteLink fc(std::move(fc_port.value()));
  SerialByteLink ap(std::move(ap_port.value()));
  AutopilotSession session(SessionConfig{}, fc);
  hil::Px4Emulator px4(hil::Px4EmulatorConfig{}, ap);
  session.set_setpoint(hover_at(0, 0, 1, 0));
  session.request_offboard();
  TimeNs now = 0;
  for (; now < 10 * kNsPerS && session.phase() != OffboardPhase::kActive; now += 10 * kNsPerMs) {
    session.step(now);
    px4.step(now);
  }
  EXPECT_EQ(session.phase(), OffboardPhase::kActive) << session.failure();
  EXPECT_TRUE(px4.armed());
  EXPECT_EQ(session.parser_stats().bad_crc + px4.parser_stats().bad_crc, 0U);
}

}  // namespace
}  // namespace ballast::drivers::autopilot

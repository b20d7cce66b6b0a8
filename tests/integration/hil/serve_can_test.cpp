// `ballast-sim serve` → the flight computer's DroneCAN node on a CAN bus: the served power module's
// BatteryInfo (10 Hz, multi-frame) and NodeStatus (1 Hz) reach the node, and the node's NodeStatus reaches
// the power module. Over the local bus at a socket path (this CI's kernel has no CAN), and over vcan0
// where the kernel has CAN.
#include <thread>

#include <sys/socket.h>

#include <gtest/gtest.h>

#include "drivers/autopilot/can_transport.hpp"
#include "drivers/autopilot/dronecan_node.hpp"
#include "drivers/io/clock.hpp"
#include "serve_rig.hpp"
#include "sim/serve_can_bus.hpp"
#include "sim/serve_devices.hpp"

namespace ballast::test {
namespace {

namespace dc = drivers::dronecan;

/// Runs our node against a served power module for `seconds` of wall time and checks what it heard
/// against the battery states the simulator produced.
void fly_node_on_bus(sim::WireServer& server, RecordingObserver& sent, dc::CanTransport& transport, double seconds) {
  dc::NodeConfig ours;
  ours.node_id = 100;
  dc::DroneCanNode node(ours, transport);
  {
    ServerThread thread(server);
    const TimeNs t0 = drivers::io::monotonic_now_ns();
    while (drivers::io::monotonic_now_ns() - t0 < seconds_to_ns(seconds)) {
      node.step(drivers::io::monotonic_now_ns(), 5 * kNsPerMs);
    }
    thread.stop();
    for (int i = 0; i < 10; ++i) node.step(drivers::io::monotonic_now_ns(), 2 * kNsPerMs);
  }
  const sim::ServeStats& st = server.stats();
  ASSERT_GE(st.battery_infos, 10U);
  EXPECT_EQ(st.can_back_pressure, 0U);
  EXPECT_EQ(node.stats().battery_infos, st.battery_infos) << "every BatteryInfo published arrived whole";
  EXPECT_EQ(node.reassembler_stats().bad_crc + node.reassembler_stats().toggle_errors +
                node.reassembler_stats().missing_start + node.reassembler_stats().timeouts,
            0U);
  EXPECT_GE(node.stats().node_statuses_heard, 1U) << "the power module's NodeStatus";
  ASSERT_NE(server.power_module_stats(), nullptr);
  EXPECT_GE(server.power_module_stats()->node_statuses_heard, 1U) << "our NodeStatus reached the power module";

  // The last reading is the last simulated battery state, through float16 on the wire.
  ASSERT_FALSE(sent.battery().empty());
  const sim::BatteryState& last = sent.battery().back();
  const dc::BatteryInfo want = sim::battery_info(last, server.simulator().scenario().battery);
  const dc::BatteryReading& got = node.battery();
  EXPECT_EQ(got.source_node, 10);
  EXPECT_FLOAT_EQ(got.voltage_v, dc::float_from_float16(dc::float16_from_float(want.voltage_v)));
  EXPECT_FLOAT_EQ(got.current_a, dc::float_from_float16(dc::float16_from_float(want.current_a)));
  EXPECT_EQ(got.state_of_charge_pct, want.state_of_charge_pct);
  EXPECT_NEAR(got.voltage_v, server.simulator().battery().voltage_v(), 0.02);
  EXPECT_GT(got.voltage_v, 14.0F);
  EXPECT_LT(got.voltage_v, 16.85F) << "a 4S pack";
}

TEST(ServeCan, NodeHearsTheSimulatedBatteryOnTheLocalBus) {
  TempDir dir("serve-can");
  const auto path = dir.path() / "can.sock";
  sim::ServeConfig config = quiet_config();
  sim::ServeCan can;
  can.kind = sim::ServeCan::Kind::kLocal;
  can.target = path.string();
  config.can = can;
  RecordingObserver sent(64, 1024);
  auto server = sim::WireServer::create(box_scenario(), config, &sent);
  ASSERT_TRUE(server.ok()) << server.error().message;
  auto transport = dc::LocalCanTransport::connect(path.string());
  ASSERT_TRUE(transport.ok()) << transport.error().message;
  fly_node_on_bus(*server.value(), sent, transport.value(), 1.3);
  server.value().reset();
  EXPECT_FALSE(std::filesystem::exists(path)) << "the bus socket goes with the server";
}

TEST(ServeCan, ConnectingToNoBusNamesThePath) {
  TempDir dir("serve-can");
  const auto path = (dir.path() / "nobody.sock").string();
  auto transport = dc::LocalCanTransport::connect(path);
  ASSERT_FALSE(transport.ok());
  EXPECT_NE(transport.error().message.find(path), std::string::npos) << transport.error().message;
}

TEST(ServeCan, LocalBusRelaysFramesBetweenNodes) {
  TempDir dir("serve-can");
  const auto path = dir.path() / "bus.sock";
  auto bus = sim::LocalCanBus::listen(path);
  ASSERT_TRUE(bus.ok()) << bus.error().message;
  auto a = dc::LocalCanTransport::connect(path.string());
  auto b = dc::LocalCanTransport::connect(path.string());
  ASSERT_TRUE(a.ok() && b.ok());
  can_frame f{};
  f.can_id = CAN_EFF_FLAG | 0x1001557D;
  f.can_dlc = 3;
  f.data[0] = 1;
  f.data[1] = 2;
  f.data[2] = 0xC0;
  ASSERT_EQ(a->send(f), dc::SendResult::kSent);
  can_frame at_bus{};
  TimeNs stamp = 0;
  ASSERT_EQ(bus.value()->receive(at_bus, stamp, 100 * kNsPerMs), dc::ReceiveResult::kFrame);
  EXPECT_EQ(at_bus.can_id, f.can_id);
  EXPECT_EQ(bus.value()->clients(), 2U);
  can_frame at_b{};
  ASSERT_EQ(b->receive(at_b, stamp, 100 * kNsPerMs), dc::ReceiveResult::kFrame) << "relayed to the other node";
  EXPECT_EQ(at_b.data[1], 2);
  can_frame at_a{};
  EXPECT_EQ(a->receive(at_a, stamp, 10 * kNsPerMs), dc::ReceiveResult::kNone) << "not echoed to the sender";
  // A garbage datagram on the bus is counted, not taken for a frame.
  const char junk[3] = {1, 2, 3};
  ASSERT_EQ(::send(a->fd(), junk, sizeof(junk), 0), 3);
  EXPECT_EQ(bus.value()->receive(at_bus, stamp, 50 * kNsPerMs), dc::ReceiveResult::kNone);
  EXPECT_EQ(bus.value()->stats().malformed, 1U);
}

TEST(ServeCan, RefusesToReplaceAFileThatIsNotASocket) {
  TempDir dir("serve-can");
  const auto path = dir.write("not-a-socket", "keep me");
  auto bus = sim::LocalCanBus::listen(path);
  ASSERT_FALSE(bus.ok());
  EXPECT_NE(bus.error().message.find("not a socket"), std::string::npos) << bus.error().message;
  EXPECT_TRUE(std::filesystem::exists(path));
}

TEST(ServeCan, NodeHearsTheSimulatedBatteryOnVcan) {
  if (!dc::SocketCanTransport::kernel_supports_can()) {
    GTEST_SKIP() << "socket(PF_CAN) fails with EAFNOSUPPORT on this kernel; needs a kernel with CAN and vcan0: "
                    "sudo modprobe vcan && sudo ip link add dev vcan0 type vcan && sudo ip link set up vcan0";
  }
  auto transport = dc::SocketCanTransport::open("vcan0");
  if (!transport.ok()) GTEST_SKIP() << "no vcan0 interface: " << transport.error().message;
  sim::ServeConfig config = quiet_config();
  sim::ServeCan can;
  can.kind = sim::ServeCan::Kind::kSocketCan;
  can.target = "vcan0";
  config.can = can;
  RecordingObserver sent(64, 1024);
  auto server = sim::WireServer::create(box_scenario(), config, &sent);
  ASSERT_TRUE(server.ok()) << server.error().message;
  ASSERT_TRUE(server.value()->can_skipped().empty());
  fly_node_on_bus(*server.value(), sent, transport.value(), 1.3);
}

TEST(ServeCan, SocketCanOnAKernelWithoutCanIsSkippedWithAClearMessage) {
  if (dc::SocketCanTransport::kernel_supports_can()) GTEST_SKIP() << "this kernel has CAN; nothing is skipped";
  sim::ServeConfig config = quiet_config();
  sim::ServeCan can;
  can.kind = sim::ServeCan::Kind::kSocketCan;
  can.target = "vcan0";
  config.can = can;
  auto server = sim::WireServer::create(box_scenario(), config);
  ASSERT_TRUE(server.ok()) << server.error().message;
  EXPECT_NE(server.value()->can_skipped().find("no CAN support"), std::string::npos);
  EXPECT_NE(server.value()->can_skipped().find("modprobe vcan"), std::string::npos);
  EXPECT_EQ(server.value()->power_module_stats(), nullptr);
}

}  // namespace
}  // namespace ballast::test

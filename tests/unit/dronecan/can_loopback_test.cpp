// The DroneCAN node against a power-module / ESC emulator over the frame-preserving local transport
// (socketpair SOCK_SEQPACKET carrying struct can_frame), and over real SocketCAN where the kernel has it.
#include <cstring>

#include <linux/can/error.h>

#include <gtest/gtest.h>

#include "drivers/autopilot/can_transport.hpp"
#include "drivers/autopilot/dronecan_node.hpp"
#include "support/alloc_counter.hpp"

namespace ballast::drivers::dronecan {
namespace {

BatteryInfo battery(float voltage_v, std::uint8_t soc) {
  BatteryInfo b;
  b.voltage_v = voltage_v;
  b.current_a = 10.5F;
  b.temperature_k = 300.0F;
  b.remaining_capacity_wh = 40.0F;
  b.full_charge_capacity_wh = 74.0F;
  b.state_of_charge_pct = soc;
  b.status_flags = BatteryInfo::kFlagInUse;
  const char* name = "power-module";
  b.model_name_length = 12;
  std::memcpy(b.model_name.data(), name, 12);
  return b;
}

void exercise_bus(CanTransport& fc_side, CanTransport& bus_side) {
  NodeConfig fc_cfg;
  fc_cfg.node_id = 100;
  DroneCanNode fc(fc_cfg, fc_side);
  NodeConfig pm_cfg;
  pm_cfg.node_id = 10;  // the power module / ESC side
  DroneCanNode pm(pm_cfg, bus_side);
  std::uint8_t battery_tid = 0;
  std::uint8_t esc_tid = 0;
  TimeNs now = 0;
  // 3.5 s of bus traffic: BatteryInfo at 10 Hz (multi-frame), ESC status at 10 Hz, NodeStatus at 1 Hz each.
  for (int i = 0; i < 35; ++i, now += 100 * kNsPerMs) {
    ASSERT_TRUE(
        pm.publish(battery(16.0F - 0.01F * static_cast<float>(i), static_cast<std::uint8_t>(90 - i)), battery_tid));
    EscStatus e;
    e.esc_index = static_cast<std::uint8_t>(i % 4);
    e.rpm = 9000 + i;
    e.voltage_v = 15.5F;
    ASSERT_TRUE(pm.publish(e, esc_tid));
    pm.step(now);
    fc.step(now, 5 * kNsPerMs);
  }
  fc.step(now, 5 * kNsPerMs);
  pm.step(now, 5 * kNsPerMs);
  EXPECT_EQ(fc.stats().battery_infos, 35U);
  EXPECT_EQ(fc.stats().esc_statuses, 35U);
  EXPECT_EQ(fc.battery().source_node, 10);
  EXPECT_FLOAT_EQ(fc.battery().voltage_v, float_from_float16(float16_from_float(16.0F - 0.34F)));
  EXPECT_EQ(fc.battery().state_of_charge_pct, 90 - 34);
  EXPECT_EQ(fc.escs()[2].status.rpm, 9000 + 34);
  EXPECT_GE(fc.stats().node_statuses_heard, 3U) << "the power module's NodeStatus at 1 Hz";
  EXPECT_GE(pm.stats().node_statuses_heard, 3U) << "our NodeStatus at 1 Hz reaches the bus";
  EXPECT_GE(fc.stats().node_status_sent, 4U);
  EXPECT_LE(fc.stats().node_status_sent, 5U);
  EXPECT_EQ(fc.reassembler_stats().bad_crc + fc.reassembler_stats().toggle_errors, 0U);
}

TEST(DroneCanLocalBus, NodeHearsBatteryAndEscsAndPublishesNodeStatus) {
  auto pair = LocalCanTransport::make_pair();
  ASSERT_TRUE(pair.ok()) << pair.error().message;
  exercise_bus(pair->a, pair->b);
}

TEST(DroneCanLocalBus, ReceivePathDoesNotAllocate) {
  auto pair = LocalCanTransport::make_pair();
  ASSERT_TRUE(pair.ok());
  DroneCanNode fc(NodeConfig{}, pair->a);
  NodeConfig pm_cfg;
  pm_cfg.node_id = 10;
  DroneCanNode pm(pm_cfg, pair->b);
  std::uint8_t tid = 0;
  fc.step(0);
  test::AllocationWindow window;
  for (int i = 0; i < 200; ++i) {
    (void)pm.publish(battery(15.0F, 50), tid);
    fc.step(i * kNsPerMs, kNsPerMs);
  }
  EXPECT_EQ(window.allocations(), 0U);
  EXPECT_EQ(fc.stats().battery_infos, 200U);
}

TEST(DroneCanLocalBus, FullTransmitQueueIsBackPressureNotFailure) {
  auto pair = LocalCanTransport::make_pair();
  ASSERT_TRUE(pair.ok());
  can_frame f{};
  f.can_id = CAN_EFF_FLAG | 0x1001557D;
  f.can_dlc = 8;
  SendResult last = SendResult::kSent;
  int sent = 0;
  for (int i = 0; i < 100000 && last == SendResult::kSent; ++i) {
    last = pair->a.send(f);
    if (last == SendResult::kSent) ++sent;
  }
  EXPECT_EQ(last, SendResult::kBackPressure) << "nobody reads side b: the socket buffer fills";
  EXPECT_GT(sent, 10);
  EXPECT_EQ(pair->a.stats().back_pressure, 1U);
  EXPECT_EQ(pair->a.stats().send_errors, 0U);
}

TEST(DroneCanLocalBus, ErrorFramesAreCountedAndBusOffReported) {
  auto pair = LocalCanTransport::make_pair();
  ASSERT_TRUE(pair.ok());
  can_frame err{};
  err.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  err.can_dlc = CAN_ERR_DLC;
  ASSERT_EQ(pair->b.send(err), SendResult::kSent);
  can_frame data{};
  data.can_id = CAN_EFF_FLAG | 0x1001557D;
  data.can_dlc = 1;
  data.data[0] = 0xC0;
  ASSERT_EQ(pair->b.send(data), SendResult::kSent);
  can_frame got{};
  TimeNs stamp = 0;
  ASSERT_EQ(pair->a.receive(got, stamp, 10 * kNsPerMs), ReceiveResult::kFrame);
  EXPECT_EQ(got.can_id, data.can_id) << "the error frame is consumed, the data frame delivered";
  EXPECT_EQ(pair->a.stats().error_frames, 1U);
  EXPECT_EQ(pair->a.stats().bus_off, 1U);
  EXPECT_TRUE(pair->a.stats().bus_off_now);
  EXPECT_GT(stamp, 0);
}

// ---- real SocketCAN (vcan) ----

constexpr const char* kVcanHowTo =
    "needs a kernel with CAN and a vcan0 interface: sudo modprobe vcan && sudo ip link add dev vcan0 type vcan "
    "&& sudo ip link set up vcan0";

TEST(DroneCanSocketCan, ReportsMissingKernelSupportClearly) {
  if (SocketCanTransport::kernel_supports_can()) GTEST_SKIP() << "this kernel has CAN; nothing to report";
  auto t = SocketCanTransport::open("vcan0");
  ASSERT_FALSE(t.ok());
  EXPECT_NE(t.error().message.find("this kernel has no CAN support"), std::string::npos) << t.error().message;
  EXPECT_NE(t.error().message.find("modprobe vcan"), std::string::npos);
}

TEST(DroneCanSocketCan, NodeRunsOverVcan) {
  if (!SocketCanTransport::kernel_supports_can()) {
    GTEST_SKIP() << "socket(PF_CAN) fails with EAFNOSUPPORT on this kernel; " << kVcanHowTo;
  }
  auto a = SocketCanTransport::open("vcan0");
  if (!a.ok()) GTEST_SKIP() << a.error().message << "; " << kVcanHowTo;
  auto b = SocketCanTransport::open("vcan0");
  ASSERT_TRUE(b.ok()) << b.error().message;
  exercise_bus(*a, *b);
}

}  // namespace
}  // namespace ballast::drivers::dronecan

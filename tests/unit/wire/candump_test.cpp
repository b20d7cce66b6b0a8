// candump -L logs and DroneCAN transfers: line parsing, single- and multi-frame transfers through the
// driver's reassembler, a transfer with a wrong CRC reported, unknown types listed by id.
#include <gtest/gtest.h>

#include "drivers/autopilot/dronecan_codec.hpp"
#include "drivers/autopilot/dronecan_messages.hpp"
#include "wire/candump_log.hpp"
#include "wire/dronecan_json.hpp"

namespace ballast::wire {
namespace {

namespace can = drivers::dronecan;

TEST(CandumpLine, ParsesExtendedStandardRemoteErrorAndFdLines) {
  CandumpLine l;
  auto k = parse_candump_line("(1436509052.249713) can0 1F334455#1122334455667788", l);
  ASSERT_TRUE(k.ok()) << k.error().message;
  EXPECT_EQ(*k, CandumpKind::kFrame);
  EXPECT_EQ(l.stamp_ns, 1'436'509'052'249'713'000LL);
  EXPECT_EQ(l.interface, "can0");
  EXPECT_EQ(l.frame.can_id, 0x1F334455U | CAN_EFF_FLAG);
  EXPECT_EQ(l.frame.can_dlc, 8);
  EXPECT_EQ(l.frame.data[7], 0x88);
  ASSERT_TRUE(parse_candump_line("(0.000001) vcan1 123#", l).ok());
  EXPECT_EQ(l.frame.can_id, 0x123U);
  EXPECT_EQ(l.frame.can_dlc, 0);
  ASSERT_TRUE(parse_candump_line("(1.5e) can0 1#", l).ok() == false);
  ASSERT_TRUE(parse_candump_line("(10.000000) can0 00000123#R", l).ok());
  EXPECT_NE(l.frame.can_id & CAN_RTR_FLAG, 0U);
  ASSERT_TRUE(parse_candump_line("(10.000000) can0 20000004#0004000000000000", l).ok());
  EXPECT_NE(l.frame.can_id & CAN_ERR_FLAG, 0U);
  EXPECT_EQ(*parse_candump_line("(10.000000) can0 123##1112233", l), CandumpKind::kCanFd);
  EXPECT_EQ(*parse_candump_line("   ", l), CandumpKind::kBlank);
  ASSERT_TRUE(parse_candump_line("(10.000000) can0 123#11.22.33", l).ok()) << "dots between bytes are allowed";
  EXPECT_EQ(l.frame.can_dlc, 3);
}

TEST(CandumpLine, MalformedLinesSayWhatIsWrong) {
  CandumpLine l;
  auto expect_error = [&](const char* line, const char* says) {
    auto k = parse_candump_line(line, l);
    ASSERT_FALSE(k.ok()) << line;
    EXPECT_NE(k.error().message.find(says), std::string::npos) << line << " → " << k.error().message;
  };
  expect_error("can0 123#00", "expected '(seconds.microseconds)'");
  expect_error("(12.5) can0 123#00", "not seconds.microseconds");
  expect_error("(12.500000) can0 12G#00", "not hexadecimal");
  expect_error("(12.500000) can0 1234#00", "3 (standard) or 8 (extended)");
  expect_error("(12.500000) can0 123#001", "odd number of hex digits");
  expect_error("(12.500000) can0 123#001122334455667788", "longer than 8 bytes");
  expect_error("(12.500000) can0 40000000#00", "exceeds 29 bits");  // 2xxxxxxx would be an error frame
  expect_error("(12.500000) can0 800#00", "exceeds 0x7FF");
  expect_error("(12.500000) can0 123", "no '#'");
}

TEST(CandumpLine, FormatIsTheInverseOfParse) {
  can_frame f{};
  f.can_id = 0x1040A0BU | CAN_EFF_FLAG;
  f.can_dlc = 5;
  for (int i = 0; i < 5; ++i) f.data[i] = static_cast<std::uint8_t>(0xA0 + i);
  const std::string line = format_candump_line(1'700'000'000'000'042'000LL, "can0", f);
  EXPECT_EQ(line, "(1700000000.000042) can0 01040A0B#A0A1A2A3A4");
  CandumpLine back;
  ASSERT_TRUE(parse_candump_line(line, back).ok());
  EXPECT_EQ(back.frame.can_id, f.can_id);
  EXPECT_EQ(back.frame.can_dlc, f.can_dlc);
  EXPECT_EQ(std::memcmp(back.frame.data, f.data, 5), 0);
}

/// Appends the candump lines of one transfer.
template <class M>
void append_transfer(std::string& log, const M& m, std::uint8_t source, std::uint8_t transfer_id, TimeNs& t_ns,
                     int corrupt_frame = -1) {
  std::array<std::uint8_t, 64> payload{};
  const std::size_t n = m.encode(payload);
  std::array<can_frame, 16> frames{};
  can::CanId id;
  id.data_type_id = M::kId;
  id.source = source;
  const std::size_t count =
      can::encode_transfer(id, M::kSignature, transfer_id, std::span<const std::uint8_t>(payload.data(), n), frames);
  for (std::size_t k = 0; k < count; ++k) {
    if (static_cast<int>(k) == corrupt_frame) frames[k].data[2] ^= 0x10;  // a payload bit flipped on the bus
    log += format_candump_line(t_ns, "can0", frames[k]) + "\n";
    t_ns += 200 * kNsPerUs;
  }
}

struct Decoded {
  DronecanLogStats stats;
  std::vector<DronecanLogEvent> events;
  std::vector<nlohmann::ordered_json> fields;
};

Decoded decode(const std::string& log) {
  Decoded d;
  d.stats = decode_dronecan_log(log, [&](const DronecanLogEvent& e) {
    d.events.push_back(e);
    std::string error;
    d.fields.push_back(e.kind == DronecanLogEvent::Kind::kTransfer
                           ? dronecan_fields(e.id.data_type_id, e.transfer.payload, error)
                           : nlohmann::ordered_json());
  });
  return d;
}

TEST(DronecanLog, DecodesSingleAndMultiFrameTransfers) {
  std::string log;
  TimeNs t = 1'700'000'000 * kNsPerS;
  can::NodeStatus status;  // 7 bytes: one frame
  status.uptime_sec = 1234;
  status.health = can::NodeStatus::kWarning;
  append_transfer(log, status, 10, 3, t);
  can::BatteryInfo battery;  // 23 + 6 name bytes + 2 CRC bytes: five frames of 7
  battery.voltage_v = 16.5F;
  battery.current_a = -2.25F;
  battery.state_of_charge_pct = 87;
  battery.model_name_length = 6;
  std::memcpy(battery.model_name.data(), "pm-4s1", 6);
  append_transfer(log, battery, 11, 4, t);
  can::EscStatus esc;  // 14 bytes: three frames
  esc.rpm = -4200;
  esc.esc_index = 2;
  append_transfer(log, esc, 20, 5, t);

  const Decoded d = decode(log);
  EXPECT_EQ(d.stats.frames, 1U + 5U + 3U);
  EXPECT_EQ(d.stats.transfers, 3U);
  EXPECT_EQ(d.stats.reassembler.bad_crc, 0U);
  ASSERT_EQ(d.events.size(), 3U);
  EXPECT_EQ(d.events[0].id.data_type_id, can::NodeStatus::kId);
  EXPECT_EQ(d.events[0].id.source, 10);
  EXPECT_EQ(d.events[0].transfer_id, 3);
  EXPECT_EQ(d.events[0].line, 1U);
  EXPECT_EQ(d.fields[0]["uptime_sec"], 1234);
  EXPECT_EQ(d.fields[0]["health"], 1);
  EXPECT_EQ(d.events[1].id.source, 11);
  EXPECT_EQ(d.events[1].line, 6U) << "reported at the frame that completes it";
  EXPECT_EQ(d.fields[1]["voltage"], 16.5);
  EXPECT_EQ(d.fields[1]["current"], -2.25);
  EXPECT_EQ(d.fields[1]["state_of_charge_pct"], 87);
  EXPECT_EQ(d.fields[1]["model_name"], "pm-4s1");
  EXPECT_EQ(d.fields[2]["rpm"], -4200);
  EXPECT_EQ(d.fields[2]["esc_index"], 2);
  EXPECT_STREQ(dronecan_type_name(d.events[1].id.data_type_id), "uavcan.equipment.power.BatteryInfo");
}

TEST(DronecanLog, TransferWithAWrongCrcIsReportedAndTheOthersDecode) {
  std::string log;
  TimeNs t = 0;
  can::BatteryInfo battery;
  battery.voltage_v = 15.0F;
  append_transfer(log, battery, 11, 1, t);
  append_transfer(log, battery, 11, 2, t, /*corrupt_frame=*/1);
  append_transfer(log, battery, 11, 3, t);
  const Decoded d = decode(log);
  EXPECT_EQ(d.stats.transfers, 2U);
  EXPECT_EQ(d.stats.reassembler.bad_crc, 1U);
  ASSERT_EQ(d.events.size(), 3U);
  EXPECT_EQ(d.events[1].kind, DronecanLogEvent::Kind::kError);
  EXPECT_NE(d.events[1].message.find("CRC mismatch"), std::string::npos) << d.events[1].message;
  EXPECT_EQ(d.events[1].id.source, 11);
  EXPECT_EQ(d.events[1].transfer_id, 2);
  EXPECT_EQ(d.fields[2]["voltage"], 15.0);
}

TEST(DronecanLog, UnknownTypesMalformedLinesAndErrorFramesAreListed) {
  std::string log = "(5.000000) can0 0A041501#00112233C7\n";  // type 0x0415 = 1045, source 1: single frame
  log += "this is not a candump line\n";
  log += "(5.000100) can0 20000004#0004000000000000\n";  // controller problem
  log += "(5.000200) can0 123#0102\n";                   // 11-bit: not DroneCAN
  log += "\n";
  const Decoded d = decode(log);
  EXPECT_EQ(d.stats.lines, 4U);
  EXPECT_EQ(d.stats.unknown_type_transfers, 1U);
  EXPECT_EQ(d.stats.malformed_lines, 1U);
  EXPECT_EQ(d.stats.error_frames, 1U);
  EXPECT_EQ(d.stats.standard_frames, 1U);
  ASSERT_EQ(d.events.size(), 3U);
  EXPECT_EQ(d.events[0].kind, DronecanLogEvent::Kind::kUnknownType);
  EXPECT_EQ(d.events[0].id.data_type_id, 1045);
  EXPECT_EQ(d.events[0].id.source, 1);
  EXPECT_EQ(d.events[1].kind, DronecanLogEvent::Kind::kError);
  EXPECT_EQ(d.events[1].line, 2U);
  EXPECT_NE(d.events[1].message.find("expected '(seconds.microseconds)'"), std::string::npos);
  EXPECT_NE(d.events[2].message.find("CAN error frame"), std::string::npos);
}

}  // namespace
}  // namespace ballast::wire

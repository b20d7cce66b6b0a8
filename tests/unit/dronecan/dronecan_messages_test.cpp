#include "drivers/autopilot/dronecan_messages.hpp"

#include <cmath>
#include <cstring>
#include <limits>

#include <gtest/gtest.h>

namespace ballast::drivers::dronecan {
namespace {

TEST(DsdlBits, ScalarsPackMostSignificantBitFirst) {
  std::array<std::uint8_t, 4> buf{};
  encode_scalar(buf, 0, 2, 0b11);   // bits 0–1
  encode_scalar(buf, 2, 3, 0b010);  // bits 2–4
  encode_scalar(buf, 5, 3, 0b101);  // bits 5–7
  EXPECT_EQ(buf[0], 0b11010101);
  // An 11-bit value: low byte first, then the top 3 bits left-aligned in the next byte.
  buf.fill(0);
  encode_scalar(buf, 0, 11, 0x5A5);  // 101 1010 0101
  EXPECT_EQ(buf[0], 0xA5);
  EXPECT_EQ(buf[1], 0b10100000);
  EXPECT_EQ(decode_scalar(buf, 0, 11), 0x5A5U);
  // Straddling a byte boundary at an odd offset round-trips.
  buf.fill(0);
  encode_scalar(buf, 3, 18, 0x2ABCD);
  EXPECT_EQ(decode_scalar(buf, 3, 18), 0x2ABCDU);
  EXPECT_EQ(sign_extend(0x3FFFF, 18), -1);
  EXPECT_EQ(sign_extend(0x20000, 18), -131072);
  EXPECT_EQ(sign_extend(0x1FFFF, 18), 131071);
}

TEST(DsdlFloat16, ConvertsExactValuesRoundsAndSaturates) {
  EXPECT_EQ(float16_from_float(1.0F), 0x3C00);
  EXPECT_EQ(float16_from_float(-2.0F), 0xC000);
  EXPECT_EQ(float16_from_float(65504.0F), 0x7BFF);
  EXPECT_EQ(float16_from_float(1e6F), 0x7C00) << "saturates to +inf";
  EXPECT_EQ(float16_from_float(std::numeric_limits<float>::infinity()), 0x7C00);
  EXPECT_EQ(float16_from_float(5.9604645e-08F), 0x0001) << "smallest subnormal";
  EXPECT_EQ(float16_from_float(0.0F), 0x0000);
  EXPECT_EQ(float16_from_float(1.0F + 1.0F / 2048.0F), 0x3C00) << "halfway rounds to even";
  EXPECT_EQ(float16_from_float(1.0F + 3.0F / 2048.0F), 0x3C02);
  EXPECT_TRUE(std::isnan(float_from_float16(float16_from_float(std::nanf("")))));
  EXPECT_EQ(float_from_float16(0x3555), 0.333251953125F);
  EXPECT_EQ(float_from_float16(0x0001), 5.9604645e-08F);
  for (std::uint32_t h = 0; h < 0x7C00; ++h) {  // every finite positive half survives the round trip
    ASSERT_EQ(float16_from_float(float_from_float16(static_cast<std::uint16_t>(h))), h);
  }
}

TEST(DroneCanNodeStatus, LayoutIsUptimeThenHealthModeSubModeThenVendorCode) {
  NodeStatus s;
  s.uptime_sec = 0x01020304;
  s.health = NodeStatus::kWarning;    // 01
  s.mode = NodeStatus::kMaintenance;  // 010
  s.sub_mode = 5;                     // 101
  s.vendor_specific_status_code = 0xBEEF;
  std::array<std::uint8_t, 7> b{};
  ASSERT_EQ(s.encode(b), 7U);
  const std::array<std::uint8_t, 7> expected = {0x04, 0x03, 0x02, 0x01, 0b01010101, 0xEF, 0xBE};
  EXPECT_EQ(b, expected);
  NodeStatus back;
  ASSERT_TRUE(NodeStatus::decode(b, back));
  EXPECT_EQ(back.uptime_sec, s.uptime_sec);
  EXPECT_EQ(back.health, s.health);
  EXPECT_EQ(back.mode, s.mode);
  EXPECT_EQ(back.sub_mode, s.sub_mode);
  EXPECT_EQ(back.vendor_specific_status_code, 0xBEEF);
  EXPECT_FALSE(NodeStatus::decode(std::span(b.data(), 6), back));
}

TEST(DroneCanBatteryInfo, FixedPartIs23BytesAndTheNameTakesTheRest) {
  BatteryInfo b;
  b.temperature_k = 298.0F;
  b.voltage_v = 16.25F;
  b.current_a = 12.5F;
  b.average_power_10sec_w = 200.0F;
  b.remaining_capacity_wh = 55.5F;
  b.full_charge_capacity_wh = 74.0F;
  b.hours_to_full_charge = 0.0F;
  b.status_flags = BatteryInfo::kFlagInUse | BatteryInfo::kFlagBmsError;  // uses the 11th bit range
  b.state_of_health_pct = 98;
  b.state_of_charge_pct = 75;
  b.state_of_charge_pct_stdev = 3;
  b.battery_id = 1;
  b.model_instance_id = 0xDEADBEEF;
  const char* name = "4S 5000mAh";
  b.model_name_length = static_cast<std::uint8_t>(std::strlen(name));
  std::memcpy(b.model_name.data(), name, b.model_name_length);
  std::array<std::uint8_t, 64> buf{};
  const std::size_t n = b.encode(buf);
  ASSERT_EQ(n, 23U + 10U);
  // voltage at bits 16–31: float16(16.25) = 0x4C10, little-endian.
  EXPECT_EQ(buf[2], 0x10);
  EXPECT_EQ(buf[3], 0x4C);
  // The name is byte-aligned after 184 bits.
  EXPECT_EQ(std::memcmp(buf.data() + 23, name, 10), 0);
  BatteryInfo back;
  ASSERT_TRUE(BatteryInfo::decode(std::span(buf.data(), n), back));
  EXPECT_EQ(back.voltage_v, 16.25F);
  EXPECT_EQ(back.current_a, 12.5F);
  EXPECT_EQ(back.temperature_k, 298.0F);
  EXPECT_EQ(back.remaining_capacity_wh, 55.5F);
  EXPECT_EQ(back.status_flags, b.status_flags);
  EXPECT_EQ(back.state_of_health_pct, 98);
  EXPECT_EQ(back.state_of_charge_pct, 75);
  EXPECT_EQ(back.state_of_charge_pct_stdev, 3);
  EXPECT_EQ(back.battery_id, 1);
  EXPECT_EQ(back.model_instance_id, 0xDEADBEEFU);
  EXPECT_EQ(back.model_name_length, 10);
  EXPECT_STREQ(back.model_name.data(), name);
  EXPECT_FALSE(BatteryInfo::decode(std::span(buf.data(), 22), back)) << "shorter than the fixed part";
  EXPECT_FALSE(BatteryInfo::decode(std::span(buf.data(), 23 + 32), back)) << "name longer than 31";
}

TEST(DroneCanEscStatus, NegativeRpmAndPackedIndexRoundTrip) {
  EscStatus e;
  e.error_count = 7;
  e.voltage_v = 16.0F;
  e.current_a = 3.5F;
  e.temperature_k = 320.0F;
  e.rpm = -12345;
  e.power_rating_pct = 42;
  e.esc_index = 3;
  std::array<std::uint8_t, 14> buf{};
  ASSERT_EQ(e.encode(buf), 14U);
  EscStatus back;
  ASSERT_TRUE(EscStatus::decode(buf, back));
  EXPECT_EQ(back.error_count, 7U);
  EXPECT_EQ(back.voltage_v, 16.0F);
  EXPECT_EQ(back.rpm, -12345);
  EXPECT_EQ(back.power_rating_pct, 42);
  EXPECT_EQ(back.esc_index, 3);
  // 110 bits end 6 bits into byte 13: its two low bits are padding.
  EXPECT_EQ(buf[13] & 0x03, 0);
}

}  // namespace
}  // namespace ballast::drivers::dronecan

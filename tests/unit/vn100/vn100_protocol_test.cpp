#include "drivers/vn100/vn100_protocol.hpp"

#include <cstring>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace ballast::drivers::vn100 {
namespace {

std::span<const std::uint8_t> bytes_of(std::string_view s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

TEST(Vn100Crc, XmodemCheckValueIs0x31C3) { EXPECT_EQ(crc16_xmodem(bytes_of("123456789")), 0x31C3); }

TEST(Vn100Crc, CrcOverPacketIncludingItsCrcIsZero) {
  Vn100Measurement m;
  m.time_startup_ns = 123456789;
  std::array<std::uint8_t, 64> p{};
  const std::size_t n = write_common_packet(m, kTimeStartup, p);
  ASSERT_EQ(n, 1U + 1 + 2 + 8 + 2);
  EXPECT_EQ(crc16_xmodem(std::span<const std::uint8_t>(p.data() + 1, n - 1)), 0);
}

TEST(Vn100Checksum, Xor8MatchesPublishedCommands) {
  // Checksums as they appear in VectorNav examples and user code ("$VNRRG,8*4B" etc.).
  EXPECT_EQ(xor8("VNRRG,8"), 0x4B);
  EXPECT_EQ(xor8("VNWRG,75,1,04,05,0129,0010"), 0x63);
  EXPECT_EQ(xor8("VNSIH,0.0"), 0x48);
}

TEST(Vn100Fields, CommonGroupSizesFollowTheIcdTable) {
  const std::size_t expected[15] = {8, 8, 8, 12, 16, 12, 24, 12, 12, 24, 20, 28, 2, 4, 8};
  std::size_t total = 0;
  for (unsigned bit = 0; bit < 15; ++bit) {
    EXPECT_EQ(common_field_size(bit), expected[bit]) << "bit " << bit;
    EXPECT_EQ(common_payload_size(static_cast<std::uint16_t>(1U << bit)), expected[bit]);
    total += expected[bit];
  }
  EXPECT_EQ(common_payload_size(0x7FFF), total);
  EXPECT_EQ(common_field_size(15), 0U);
  // TimeStartup + Quaternion + AngularRate + Accel: 8 + 16 + 12 + 12 = 48 B payload, 54 B packet.
  EXPECT_EQ(common_packet_size(kTimeStartup | kQuaternion | kAngularRate | kAccel), 54U);
}

// Appends little-endian values to a hand-built payload.
struct Bytes {
  std::vector<std::uint8_t> v;
  template <class T>
  Bytes& put(T x) {
    std::uint8_t b[sizeof(T)];
    std::memcpy(b, &x, sizeof(T));
    v.insert(v.end(), b, b + sizeof(T));
    return *this;
  }
};

TEST(Vn100Fields, DecodesEveryCommonFieldFromHandBuiltBytes) {
  Bytes b;
  b.put<std::uint64_t>(1'000'000'001ULL)     // TimeStartup
      .put<std::uint64_t>(2'000'000'002ULL)  // TimeGps
      .put<std::uint64_t>(3'000'000'003ULL)  // TimeSyncIn
      .put(10.5F)
      .put(-2.25F)
      .put(1.0F)  // YawPitchRoll
      .put(0.1F)
      .put(0.2F)
      .put(0.3F)
      .put(0.9F)  // Quaternion
      .put(0.01F)
      .put(-0.02F)
      .put(0.03F)  // AngularRate
      .put(63.4)
      .put(10.4)
      .put(50.0)  // Position (f64)
      .put(1.5F)
      .put(-0.5F)
      .put(0.25F)  // Velocity
      .put(0.1F)
      .put(0.2F)
      .put(-9.8F)  // Accel
      .put(0.11F)
      .put(0.21F)
      .put(-9.81F)
      .put(0.011F)
      .put(-0.021F)
      .put(0.031F)  // Imu
      .put(0.2F)
      .put(0.0F)
      .put(0.45F)
      .put(31.5F)
      .put(101.3F)  // MagPres
      .put(0.005F)
      .put(0.1F)
      .put(0.2F)
      .put(0.3F)
      .put(0.01F)
      .put(0.02F)
      .put(-0.049F)                           // DeltaTheta
      .put<std::uint16_t>(0x0102)             // InsStatus
      .put<std::uint32_t>(77)                 // SyncInCnt
      .put<std::uint64_t>(4'000'000'004ULL);  // TimeGpsPps
  Vn100Measurement m;
  ASSERT_TRUE(decode_common_payload(0x7FFF, b.v, m));
  EXPECT_EQ(m.fields, 0x7FFF);
  EXPECT_EQ(m.time_startup_ns, 1'000'000'001ULL);
  EXPECT_EQ(m.time_gps_ns, 2'000'000'002ULL);
  EXPECT_EQ(m.time_sync_in_ns, 3'000'000'003ULL);
  EXPECT_EQ(m.yaw_pitch_roll_deg, Eigen::Vector3f(10.5F, -2.25F, 1.0F));
  EXPECT_EQ(m.quaternion_xyzw, Eigen::Vector4f(0.1F, 0.2F, 0.3F, 0.9F));
  EXPECT_EQ(m.angular_rate_frd_radps, Eigen::Vector3f(0.01F, -0.02F, 0.03F));
  EXPECT_EQ(m.position_lla, Eigen::Vector3d(63.4, 10.4, 50.0));
  EXPECT_EQ(m.velocity_ned_mps, Eigen::Vector3f(1.5F, -0.5F, 0.25F));
  EXPECT_EQ(m.accel_frd_mps2, Eigen::Vector3f(0.1F, 0.2F, -9.8F));
  EXPECT_EQ(m.uncomp_accel_frd_mps2, Eigen::Vector3f(0.11F, 0.21F, -9.81F));
  EXPECT_EQ(m.uncomp_gyro_frd_radps, Eigen::Vector3f(0.011F, -0.021F, 0.031F));
  EXPECT_EQ(m.mag_frd_gauss, Eigen::Vector3f(0.2F, 0.0F, 0.45F));
  EXPECT_EQ(m.temperature_c, 31.5F);
  EXPECT_EQ(m.pressure_kpa, 101.3F);
  EXPECT_EQ(m.delta_time_s, 0.005F);
  EXPECT_EQ(m.delta_theta_deg, Eigen::Vector3f(0.1F, 0.2F, 0.3F));
  EXPECT_EQ(m.delta_velocity_mps, Eigen::Vector3f(0.01F, 0.02F, -0.049F));
  EXPECT_EQ(m.ins_status, 0x0102);
  EXPECT_EQ(m.sync_in_count, 77U);
  EXPECT_EQ(m.time_gps_pps_ns, 4'000'000'004ULL);
  // One byte short or long is refused.
  b.v.pop_back();
  EXPECT_FALSE(decode_common_payload(0x7FFF, b.v, m));
}

TEST(Vn100Fields, SingleFieldPacketsPlaceEachFieldAtThePayloadStart) {
  // For each field on its own, the writer's packet is sync, group, mask, the field's bytes, CRC.
  Vn100Measurement m;
  m.accel_frd_mps2 = {1, 2, 3};
  std::array<std::uint8_t, 64> p{};
  ASSERT_EQ(write_common_packet(m, kAccel, p), 18U);
  EXPECT_EQ(p[0], 0xFA);
  EXPECT_EQ(p[1], 0x01);
  EXPECT_EQ(p[2], 0x00);
  EXPECT_EQ(p[3], 0x01);  // bit 8 → mask 0x0100, little-endian
  float x = 0;
  std::memcpy(&x, &p[4], 4);
  EXPECT_EQ(x, 1.0F);
  const std::uint16_t crc = crc16_xmodem(std::span<const std::uint8_t>(p.data() + 1, 15));
  EXPECT_EQ(p[16], crc >> 8) << "CRC is big-endian";
  EXPECT_EQ(p[17], crc & 0xFF);
}

TEST(Vn100ImuSample, LevelSensorAtRestReadsGravityUpInFlu) {
  Vn100Measurement m;
  m.fields = kAccel | kAngularRate | kQuaternion | kTimeStartup;
  m.accel_frd_mps2 = {0, 0, -9.81F};  // specific force of a level FRD body: −g along down
  m.angular_rate_frd_radps = {0.1F, 0.2F, 0.3F};
  m.quaternion_xyzw = {0, 0, 0, 1};  // body axes = NED: facing north
  m.time_startup_ns = 42;
  ImuSample s;
  ASSERT_TRUE(to_imu_sample(m, 1000, s));
  EXPECT_NEAR((s.accel_flu_mps2 - Eigen::Vector3d(0, 0, 9.81)).norm(), 0, 1e-6);
  EXPECT_NEAR((s.gyro_flu_radps - Eigen::Vector3d(0.1, -0.2, -0.3)).norm(), 0, 1e-6);
  EXPECT_TRUE(s.has_orientation);
  EXPECT_EQ(s.stamp_ns, 1000);
  EXPECT_EQ(s.sensor_time_ns, 42U);
  // Facing north in ENU is yaw +π/2; level.
  const Eigen::Vector3d forward_enu = s.orientation_enu_flu * Eigen::Vector3d::UnitX();
  EXPECT_NEAR((forward_enu - Eigen::Vector3d(0, 1, 0)).norm(), 0, 1e-6);
  const Eigen::Vector3d up_enu = s.orientation_enu_flu * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR((up_enu - Eigen::Vector3d(0, 0, 1)).norm(), 0, 1e-6);
}

TEST(Vn100ImuSample, YawPitchRollOfNinetyDegreesFacesEast) {
  Vn100Measurement m;
  m.fields = kYawPitchRoll | kImu;
  m.yaw_pitch_roll_deg = {90, 0, 0};
  m.uncomp_gyro_frd_radps = {0, 0, 0.5F};  // yawing right (clockwise from above)
  ImuSample s;
  ASSERT_TRUE(to_imu_sample(m, 0, s));
  const Eigen::Vector3d forward_enu = s.orientation_enu_flu * Eigen::Vector3d::UnitX();
  EXPECT_NEAR((forward_enu - Eigen::Vector3d(1, 0, 0)).norm(), 0, 1e-6);
  EXPECT_NEAR(s.gyro_flu_radps.z(), -0.5, 1e-6) << "clockwise yaw is negative about FLU up";
}

TEST(Vn100ImuSample, PacketWithoutInertialFieldsIsNotASample) {
  Vn100Measurement m;
  m.fields = kTimeStartup | kMagPres;
  ImuSample s;
  EXPECT_FALSE(to_imu_sample(m, 0, s));
}

// ---- stream parser ----

class Recorder : public Vn100Handler {
 public:
  void on_measurement(const Vn100Measurement& m, TimeNs) override { measurements.push_back(m); }
  void on_ascii(std::string_view body, TimeNs) override { lines.emplace_back(body); }
  std::vector<Vn100Measurement> measurements;
  std::vector<std::string> lines;
};

std::vector<std::uint8_t> packet_for(std::uint64_t t, std::uint16_t mask = kTimeStartup | kAccel | kAngularRate) {
  Vn100Measurement m;
  m.time_startup_ns = t;
  m.accel_frd_mps2 = {0.5F, -0.25F, -9.8F};
  m.angular_rate_frd_radps = {0.01F, 0.02F, static_cast<float>(t % 7)};
  std::vector<std::uint8_t> p(Vn100Parser::kMaxPacket);
  p.resize(write_common_packet(m, mask, p));
  return p;
}

TEST(Vn100Parser, PacketSplitAtEveryByteIsStillDecoded) {
  const auto p = packet_for(5);
  for (std::size_t cut = 0; cut <= p.size(); ++cut) {
    Recorder r;
    Vn100Parser parser(r);
    parser.feed(std::span(p.data(), cut), 0);
    parser.feed(std::span(p.data() + cut, p.size() - cut), 0);
    ASSERT_EQ(r.measurements.size(), 1U) << "cut at " << cut;
    EXPECT_EQ(r.measurements[0].time_startup_ns, 5U);
  }
}

TEST(Vn100Parser, ByteAtATimeStreamOfManyPacketsDecodesAll) {
  Recorder r;
  Vn100Parser parser(r);
  for (std::uint64_t t = 0; t < 50; ++t) {
    for (std::uint8_t b : packet_for(t)) parser.feed(std::span(&b, 1), 0);
  }
  ASSERT_EQ(r.measurements.size(), 50U);
  for (std::uint64_t t = 0; t < 50; ++t) EXPECT_EQ(r.measurements[t].time_startup_ns, t);
  EXPECT_EQ(parser.stats().garbage_bytes, 0U);
}

TEST(Vn100Parser, SurvivesGarbageBetweenPackets) {
  Recorder r;
  Vn100Parser parser(r);
  std::vector<std::uint8_t> stream = {0x00, 0x13, 0x37, 0xFF};
  for (auto b : packet_for(1)) stream.push_back(b);
  for (auto b : {0x55, 0xAA, 0x01}) stream.push_back(static_cast<std::uint8_t>(b));
  for (auto b : packet_for(2)) stream.push_back(b);
  parser.feed(stream, 0);
  ASSERT_EQ(r.measurements.size(), 2U);
  EXPECT_EQ(parser.stats().garbage_bytes, 7U);
}

TEST(Vn100Parser, BadCrcIsCountedAndTheNextPacketFound) {
  Recorder r;
  Vn100Parser parser(r);
  auto bad = packet_for(1);
  bad[10] ^= 0x40;
  auto good = packet_for(2);
  std::vector<std::uint8_t> stream(bad);
  stream.insert(stream.end(), good.begin(), good.end());
  parser.feed(stream, 0);
  ASSERT_EQ(r.measurements.size(), 1U);
  EXPECT_EQ(r.measurements[0].time_startup_ns, 2U);
  EXPECT_EQ(parser.stats().bad_crc, 1U);
}

TEST(Vn100Parser, PacketBehindAFalseSyncByteIsFound) {
  // A stray 0xFA 0x01 followed by a real packet: the false start swallows the packet's first bytes,
  // fails its CRC, and the parser must go back and find the real sync inside what it buffered.
  Recorder r;
  Vn100Parser parser(r);
  std::vector<std::uint8_t> stream = {0xFA, 0x01, 0x21, 0x01};  // claims TimeStartup|AngularRate|Accel
  const auto good = packet_for(9);
  stream.insert(stream.end(), good.begin(), good.end());
  stream.insert(stream.end(), good.begin(), good.end());
  parser.feed(stream, 0);
  EXPECT_EQ(r.measurements.size(), 2U);
  EXPECT_GE(parser.stats().bad_crc + parser.stats().bad_header, 1U);
}

TEST(Vn100Parser, EveryTruncatedPacketIsDroppedAndTheFollowingOnesKept) {
  // A truncated packet's header can claim a longer packet than what follows it; the parser then waits
  // for that many bytes, fails the CRC and goes back to find the packets it had buffered. With the
  // stream flowing (six more packets, > the 205-byte maximum) every following packet is recovered.
  const auto p = packet_for(3);
  for (std::size_t len = 1; len < p.size(); ++len) {
    Recorder r;
    Vn100Parser parser(r);
    std::vector<std::uint8_t> stream(p.begin(), p.begin() + static_cast<long>(len));
    for (std::uint64_t t = 4; t < 11; ++t) {
      const auto next = packet_for(t);
      stream.insert(stream.end(), next.begin(), next.end());
    }
    parser.feed(stream, 0);
    ASSERT_EQ(r.measurements.size(), 7U) << "truncated to " << len;
    for (std::size_t i = 0; i < 7; ++i) ASSERT_EQ(r.measurements[i].time_startup_ns, 4U + i) << "truncated to " << len;
  }
}

TEST(Vn100Parser, OtherGroupsAndExtensionMasksAreCountedUnsupported) {
  Recorder r;
  Vn100Parser parser(r);
  const std::uint8_t gps_group[] = {0xFA, 0x08, 0x01, 0x00};  // group 4 (GPS)
  const std::uint8_t extension[] = {0xFA, 0x01, 0x01, 0x80};  // common with bit 15
  parser.feed(gps_group, 0);
  parser.feed(extension, 0);
  parser.feed(packet_for(7), 0);
  EXPECT_EQ(parser.stats().unsupported, 2U);
  ASSERT_EQ(r.measurements.size(), 1U);
}

TEST(Vn100Parser, AsciiResponseBetweenBinaryPacketsIsDelivered) {
  Recorder r;
  Vn100Parser parser(r);
  std::array<char, 64> line{};
  const std::size_t n = format_command("VNWRG,75,2,16,01,0129", line);
  std::vector<std::uint8_t> stream = packet_for(1);
  stream.insert(stream.end(), line.begin(), line.begin() + static_cast<long>(n));
  const auto p2 = packet_for(2);
  stream.insert(stream.end(), p2.begin(), p2.end());
  parser.feed(stream, 0);
  ASSERT_EQ(r.lines.size(), 1U);
  EXPECT_EQ(r.lines[0], "VNWRG,75,2,16,01,0129");
  EXPECT_EQ(r.measurements.size(), 2U);
}

TEST(Vn100Parser, AsciiLineWithWrongChecksumIsDropped) {
  Recorder r;
  Vn100Parser parser(r);
  parser.feed(bytes_of("$VNRRG,8*4C\r\n$VNRRG,8*4B\r\n"), 0);
  ASSERT_EQ(r.lines.size(), 1U);
  EXPECT_EQ(parser.stats().ascii_bad_checksum, 1U);
}

TEST(Vn100Parser, AsciiLineWithCrc16ChecksumIsAccepted) {
  Recorder r;
  Vn100Parser parser(r);
  const std::uint16_t crc = crc16_xmodem(bytes_of("VNRRG,8"));
  char line[32];
  std::snprintf(line, sizeof line, "$VNRRG,8*%04X\r\n", crc);
  parser.feed(bytes_of(line), 0);
  ASSERT_EQ(r.lines.size(), 1U);
}

TEST(Vn100Parser, OverlongAsciiLineIsDroppedWithoutOverflow) {
  Recorder r;
  Vn100Parser parser(r);
  std::string junk = "$" + std::string(400, 'A') + "\r\n";
  parser.feed(bytes_of(junk), 0);
  parser.feed(packet_for(1), 0);
  EXPECT_EQ(r.lines.size(), 0U);
  EXPECT_EQ(r.measurements.size(), 1U);
  EXPECT_GE(parser.stats().ascii_malformed, 1U);
}

// ---- commands ----

TEST(Vn100Command, BinaryOutputWriteIsFormattedWithItsChecksum) {
  BinaryOutputConfig c;
  c.output_index = 1;
  c.async_mode = 2;
  c.rate_divisor = 16;
  c.common_fields = 0x0129;
  std::array<char, 64> out{};
  const std::size_t n = format_write_binary_output(c, out);
  char expected[64];
  std::snprintf(expected, sizeof expected, "$VNWRG,75,2,16,01,0129*%02X\r\n", xor8("VNWRG,75,2,16,01,0129"));
  EXPECT_EQ(std::string(out.data(), n), expected);
  EXPECT_DOUBLE_EQ(c.rate_hz(), 50.0);
  c.output_index = 3;
  EXPECT_EQ(c.register_id(), 77);
}

TEST(Vn100Command, ParsesEchoAndError) {
  const AsciiResponse echo = parse_response("VNWRG,76,1,4,01,0131");
  ASSERT_EQ(echo.kind, AsciiResponse::Kind::kBinaryOutputWrite);
  EXPECT_EQ(echo.output.output_index, 2);
  EXPECT_EQ(echo.output.rate_divisor, 4);
  EXPECT_EQ(echo.output.common_fields, 0x0131);
  const AsciiResponse err = parse_response("VNERR,12");
  ASSERT_EQ(err.kind, AsciiResponse::Kind::kError);
  EXPECT_EQ(err.error_code, 12);
  EXPECT_STREQ(error_text(12), "insufficient baud rate");
  EXPECT_EQ(parse_response("VNWRG,75,1,x,01,0131").kind, AsciiResponse::Kind::kOther);
  EXPECT_EQ(parse_response("VNYPR,1.0,2.0,3.0").kind, AsciiResponse::Kind::kOther);
}

TEST(Vn100Command, RefusesConfigurationThatOverrunsTheBaudRate) {
  BinaryOutputConfig c;
  c.rate_divisor = 1;        // 800 Hz
  c.common_fields = 0x0FFF;  // 188-byte packets → 1.5 Mbit/s
  const Status s = check_output_config(c, 115200);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("more than 115200 baud carries"), std::string::npos) << s.error().message;
  c.common_fields = kAccel | kAngularRate;  // 34 B × 800 Hz × 10 = 272 kbit/s
  EXPECT_TRUE(check_output_config(c, 921600).ok());
  c.rate_divisor = 0;
  EXPECT_FALSE(check_output_config(c, 921600).ok());
}

}  // namespace
}  // namespace ballast::drivers::vn100

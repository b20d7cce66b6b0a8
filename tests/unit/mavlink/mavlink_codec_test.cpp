#include "drivers/autopilot/mavlink_codec.hpp"

#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/alloc_counter.hpp"

namespace ballast::drivers::mavlink {
namespace {

std::vector<std::uint8_t> from_hex(const std::string& hex) {
  std::vector<std::uint8_t> out;
  for (std::size_t i = 0; i + 1 < hex.size(); i += 2)
    out.push_back(static_cast<std::uint8_t>(std::stoi(hex.substr(i, 2), nullptr, 16)));
  return out;
}

template <class T>
std::vector<std::uint8_t> frame_of(const T& m, FrameHeader h = {}) {
  std::vector<std::uint8_t> out(kMaxFrameBytes);
  out.resize(encode(m, h, out));
  return out;
}

class Recorder : public FrameHandler {
 public:
  void on_frame(const Frame& f) override { frames.push_back(f); }
  std::vector<Frame> frames;
};

TEST(MavlinkCrc, Mcrf4xxCheckValueIs0x6F91) {
  const char* s = "123456789";
  EXPECT_EQ(crc_mcrf4xx(std::span(reinterpret_cast<const std::uint8_t*>(s), 9)), 0x6F91);
}

TEST(MavlinkMessages, IdsCrcExtrasAndLengthsAreTheStandardOnes) {
  struct Row {
    std::uint32_t id;
    std::uint8_t extra;
    std::uint8_t length;
  };
  // common.xml / minimal.xml: id, CRC_EXTRA, payload length with extensions.
  const Row rows[] = {{0, 50, 9},    {1, 124, 43},   {30, 39, 28},  {32, 185, 28}, {76, 152, 33}, {77, 143, 10},
                      {84, 143, 53}, {147, 154, 54}, {245, 130, 2}, {253, 83, 54}, {331, 91, 233}};
  for (const Row& r : rows) {
    std::uint8_t extra = 0;
    std::uint8_t length = 0;
    ASSERT_TRUE(message_info(r.id, extra, length)) << r.id;
    EXPECT_EQ(extra, r.extra) << "msgid " << r.id;
    EXPECT_EQ(length, r.length) << "msgid " << r.id;
  }
  std::uint8_t e = 0;
  std::uint8_t l = 0;
  EXPECT_FALSE(message_info(105, e, l)) << "HIGHRES_IMU is not one of ours";
}

TEST(MavlinkFrame, HeartbeatBytesMatchAnIndependentEncoder) {
  // Produced by node-mavlink 2.3.0 (tests/tools/mavlink-js) for the same message; see also the live
  // cross-check in npm_crosscheck_test.cpp.
  Heartbeat hb;
  hb.type = 2;
  hb.autopilot = 12;
  hb.base_mode = 129;
  hb.custom_mode = 0x60000;
  hb.system_status = 4;
  EXPECT_EQ(frame_of(hb, {7, 1, 1}), from_hex("fd09000007010100000000000600020c8104039123"));
}

TEST(MavlinkFrame, TrailingZeroBytesOfThePayloadAreNotSent) {
  CommandAck ack;
  ack.command = 400;
  ack.result = 0;  // everything after the command is zero
  const auto f = frame_of(ack, {0, 1, 1});
  EXPECT_EQ(f[1], 2) << "payload length after truncation";
  EXPECT_EQ(f, from_hex("fd0200000001014d00009001a058"));
  // An all-zero payload keeps its first byte.
  ExtendedSysState e;
  EXPECT_EQ(frame_of(e)[1], 1);
}

TEST(MavlinkFrame, EveryMessageRoundTripsThroughTheParser) {
  Recorder r;
  Parser p(r);
  SetPositionTargetLocalNed sp;
  sp.time_boot_ms = 123456;
  sp.x = 1.5F;
  sp.y = -2.25F;
  sp.z = -3.0F;
  sp.yaw = 0.75F;
  sp.type_mask = 0x0DF8;
  sp.target_system = 1;
  sp.target_component = 1;
  Odometry od;
  od.time_usec = 9'876'543'210ULL;
  od.x = 4;
  od.q = {0.5F, 0.5F, -0.5F, 0.5F};
  od.pose_covariance[20] = 0.125F;
  od.quality = -3;
  od.estimator_type = kEstimatorTypeLidar;
  BatteryStatus b;
  b.voltages.fill(BatteryStatus::kCellUnused);
  b.voltages[0] = 16200;
  b.current_battery = 1250;
  b.battery_remaining = 87;
  b.fault_bitmask = 0x80000001U;
  StatusText st;
  std::memcpy(st.text.data(), "Takeoff detected", 16);
  st.severity = 6;
  CommandLong cl;
  cl.command = kCmdDoSetMode;
  cl.param = {1, 6, 0, 0, 0, 0, 7.5F};
  cl.confirmation = 2;
  SysStatus ss;
  ss.voltage_battery = 16100;
  ss.onboard_control_sensors_health_extended = 5;
  Attitude at;
  at.roll = 0.1F;
  at.yawspeed = -0.2F;
  LocalPositionNed lp;
  lp.vz = 0.5F;
  ExtendedSysState es;
  es.landed_state = 2;
  CommandAck ca;
  ca.command = 400;
  ca.result = kResultInProgress;
  ca.result_param2 = -42;
  Heartbeat hb;
  hb.custom_mode = px4_custom_mode(kPx4MainModeOffboard);

  std::uint8_t seq = 0;
  for (const auto& f : {frame_of(sp, {seq++}), frame_of(od, {seq++}), frame_of(b, {seq++}), frame_of(st, {seq++}),
                        frame_of(cl, {seq++}), frame_of(ss, {seq++}), frame_of(at, {seq++}), frame_of(lp, {seq++}),
                        frame_of(es, {seq++}), frame_of(ca, {seq++}), frame_of(hb, {seq++})}) {
    p.feed(f);
  }
  ASSERT_EQ(r.frames.size(), 11U);
  const auto sp2 = r.frames[0].as<SetPositionTargetLocalNed>();
  EXPECT_EQ(sp2.time_boot_ms, 123456U);
  EXPECT_EQ(sp2.y, -2.25F);
  EXPECT_EQ(sp2.type_mask, 0x0DF8);
  EXPECT_EQ(sp2.coordinate_frame, kFrameLocalNed);
  const auto od2 = r.frames[1].as<Odometry>();
  EXPECT_EQ(od2.time_usec, 9'876'543'210ULL);
  EXPECT_EQ(od2.q[2], -0.5F);
  EXPECT_EQ(od2.pose_covariance[20], 0.125F);
  EXPECT_EQ(od2.quality, -3);
  EXPECT_EQ(od2.estimator_type, kEstimatorTypeLidar);
  const auto b2 = r.frames[2].as<BatteryStatus>();
  EXPECT_EQ(b2.voltages[0], 16200);
  EXPECT_EQ(b2.voltages[9], BatteryStatus::kCellUnused);
  EXPECT_EQ(b2.battery_remaining, 87);
  EXPECT_EQ(b2.fault_bitmask, 0x80000001U);
  EXPECT_STREQ(r.frames[3].as<StatusText>().text.data(), "Takeoff detected");
  const auto cl2 = r.frames[4].as<CommandLong>();
  EXPECT_EQ(cl2.command, kCmdDoSetMode);
  EXPECT_EQ(cl2.param[1], 6.0F);
  EXPECT_EQ(cl2.param[6], 7.5F);
  EXPECT_EQ(cl2.confirmation, 2);
  EXPECT_EQ(r.frames[5].as<SysStatus>().onboard_control_sensors_health_extended, 5U);
  EXPECT_EQ(r.frames[6].as<Attitude>().yawspeed, -0.2F);
  EXPECT_EQ(r.frames[7].as<LocalPositionNed>().vz, 0.5F);
  EXPECT_EQ(r.frames[8].as<ExtendedSysState>().landed_state, 2);
  EXPECT_EQ(r.frames[9].as<CommandAck>().result_param2, -42);
  EXPECT_EQ(r.frames[10].as<Heartbeat>().custom_mode, 0x60000U);
  EXPECT_EQ(p.stats().frames, 11U);
  EXPECT_EQ(p.stats().sequence_gaps, 0U);
}

TEST(MavlinkParser, FrameSplitAtEveryByteIsDelivered) {
  Attitude a;
  a.roll = 0.5F;
  const auto f = frame_of(a);
  for (std::size_t cut = 0; cut <= f.size(); ++cut) {
    Recorder r;
    Parser p(r);
    p.feed(std::span(f.data(), cut));
    p.feed(std::span(f.data() + cut, f.size() - cut));
    ASSERT_EQ(r.frames.size(), 1U) << cut;
    EXPECT_EQ(r.frames[0].as<Attitude>().roll, 0.5F);
  }
}

TEST(MavlinkParser, BadCrcIsCountedAndTheNextFrameDelivered) {
  Recorder r;
  Parser p(r);
  LocalPositionNed lp;
  lp.x = 1;
  auto bad = frame_of(lp, {1});
  bad[12] ^= 0x01;
  lp.x = 2;
  const auto good = frame_of(lp, {2});
  p.feed(bad);
  p.feed(good);
  ASSERT_EQ(r.frames.size(), 1U);
  EXPECT_EQ(r.frames[0].as<LocalPositionNed>().x, 2.0F);
  EXPECT_EQ(p.stats().bad_crc, 1U);
}

TEST(MavlinkParser, FrameBehindAFalseStartIsFound) {
  // 0xFD 0x20 … looks like a 32-byte ATTITUDE start; the real frame follows inside those bytes.
  Recorder r;
  Parser p(r);
  std::vector<std::uint8_t> stream = {0xFD, 0x1C, 0x00, 0x00, 0x05, 0x01, 0x01, 0x1E, 0x00, 0x00};
  Attitude a;
  a.pitch = 0.25F;
  const auto f = frame_of(a);
  stream.insert(stream.end(), f.begin(), f.end());
  const auto hb = frame_of(Heartbeat{});  // the stream goes on: the false start's length is reached
  stream.insert(stream.end(), hb.begin(), hb.end());
  p.feed(stream);
  ASSERT_EQ(r.frames.size(), 2U);
  EXPECT_EQ(r.frames[0].as<Attitude>().pitch, 0.25F);
  EXPECT_EQ(p.stats().bad_crc, 1U);
}

TEST(MavlinkParser, EveryTruncationFollowedByGoodFramesLosesOnlyTheTruncatedOne) {
  Odometry od;
  od.x = 7;
  const auto big = frame_of(od);
  Heartbeat hb;
  hb.autopilot = kMavAutopilotPx4;
  const auto small = frame_of(hb);
  for (std::size_t len = 1; len < big.size(); ++len) {
    Recorder r;
    Parser p(r);
    std::vector<std::uint8_t> stream(big.begin(), big.begin() + static_cast<long>(len));
    for (int i = 0; i < 20; ++i) stream.insert(stream.end(), small.begin(), small.end());
    p.feed(stream);
    ASSERT_EQ(r.frames.size(), 20U) << "truncated to " << len;
  }
}

TEST(MavlinkParser, Mavlink1FramesAreIgnoredSafely) {
  // A MAVLink 1 HEARTBEAT: 0xFE len seq sys comp msgid payload crc (X.25 + CRC_EXTRA 50).
  std::vector<std::uint8_t> v1 = {0xFE, 9, 0, 1, 1, 0, 0, 0, 0, 0, 2, 12, 0, 3, 3};
  std::uint16_t crc = crc_mcrf4xx(std::span(v1.data() + 1, v1.size() - 1));
  crc = crc_accumulate(Heartbeat::kCrcExtra, crc);
  v1.push_back(static_cast<std::uint8_t>(crc & 0xFF));
  v1.push_back(static_cast<std::uint8_t>(crc >> 8));
  Recorder r;
  Parser p(r);
  p.feed(v1);
  p.feed(frame_of(Heartbeat{}));
  EXPECT_EQ(p.stats().mavlink1_ignored, 1U);
  EXPECT_EQ(r.frames.size(), 1U) << "only the MAVLink 2 frame is delivered";
  EXPECT_EQ(p.stats().garbage_bytes, 0U);
}

TEST(MavlinkParser, SignedFrameIsDeliveredAndItsSignatureSkipped) {
  auto f = frame_of(ExtendedSysState{1, 2});
  f[2] = kIncompatSigned;  // signed: recompute the CRC (the flag is covered by it) and append 13 bytes
  const std::size_t len = f[1];
  std::uint16_t crc = crc_mcrf4xx(std::span(f.data() + 1, kHeaderBytes - 1 + len));
  crc = crc_accumulate(ExtendedSysState::kCrcExtra, crc);
  f[kHeaderBytes + len] = static_cast<std::uint8_t>(crc & 0xFF);
  f[kHeaderBytes + len + 1] = static_cast<std::uint8_t>(crc >> 8);
  for (int i = 0; i < 13; ++i) f.push_back(static_cast<std::uint8_t>(0xA0 + i));
  const auto next = frame_of(Heartbeat{});
  f.insert(f.end(), next.begin(), next.end());
  Recorder r;
  Parser p(r);
  p.feed(f);
  ASSERT_EQ(r.frames.size(), 2U);
  EXPECT_EQ(r.frames[0].as<ExtendedSysState>().landed_state, 2);
  EXPECT_EQ(p.stats().signed_frames, 1U);
}

TEST(MavlinkParser, UnknownIncompatFlagDropsTheFrame) {
  auto f = frame_of(Heartbeat{});
  f[2] = 0x02;
  const std::size_t len = f[1];
  std::uint16_t crc = crc_mcrf4xx(std::span(f.data() + 1, kHeaderBytes - 1 + len));
  crc = crc_accumulate(Heartbeat::kCrcExtra, crc);
  f[kHeaderBytes + len] = static_cast<std::uint8_t>(crc & 0xFF);
  f[kHeaderBytes + len + 1] = static_cast<std::uint8_t>(crc >> 8);
  Recorder r;
  Parser p(r);
  p.feed(f);
  EXPECT_TRUE(r.frames.empty());
  EXPECT_EQ(p.stats().incompatible, 1U);
}

TEST(MavlinkParser, UnknownMessagesAreSkippedAndCounted) {
  // HIGHRES_IMU (id 105), which PX4 streams; we do not know its CRC_EXTRA, so it cannot be verified.
  std::vector<std::uint8_t> payload(62, 0x11);
  std::vector<std::uint8_t> f(kMaxFrameBytes);
  f.resize(encode_frame(105, 93, payload, {}, f));
  const auto hb = frame_of(Heartbeat{});
  f.insert(f.end(), hb.begin(), hb.end());
  Recorder r;
  Parser p(r);
  p.feed(f);
  ASSERT_EQ(r.frames.size(), 1U);
  EXPECT_EQ(r.frames[0].msgid, Heartbeat::kId);
  EXPECT_GE(p.stats().unknown_message, 1U);
}

TEST(MavlinkParser, CountsSequenceGaps) {
  Recorder r;
  Parser p(r);
  for (std::uint8_t seq : {std::uint8_t{250}, std::uint8_t{251}, std::uint8_t{254}, std::uint8_t{3}}) {
    p.feed(frame_of(Heartbeat{}, {seq, 1, 1}));
  }
  EXPECT_EQ(p.stats().sequence_gaps, 2U + 4U) << "252, 253 and 255, 0, 1, 2 were lost";
}

TEST(MavlinkParser, ParsingDoesNotAllocate) {
  Recorder r;
  r.frames.reserve(2000);
  Parser p(r);
  std::vector<std::uint8_t> stream;
  for (int i = 0; i < 100; ++i) {
    const auto f = frame_of(Odometry{}, {static_cast<std::uint8_t>(i)});
    stream.insert(stream.end(), f.begin(), f.end());
    stream.push_back(0x55);  // a byte of garbage between frames
  }
  test::AllocationWindow window;
  for (int round = 0; round < 10; ++round) p.feed(stream);
  EXPECT_EQ(window.allocations(), 0U);
  EXPECT_EQ(r.frames.size(), 1000U);
}

}  // namespace
}  // namespace ballast::drivers::mavlink

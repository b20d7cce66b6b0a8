// MAVLink logs: JSON ↔ payload for every message the driver knows, .tlog and raw streams with corrupt
// bytes, unknown messages listed by id.
#include "wire/mavlink_log.hpp"

#include <gtest/gtest.h>

#include "drivers/autopilot/mavlink_codec.hpp"
#include "drivers/autopilot/mavlink_messages.hpp"
#include "wire/mavlink_json.hpp"

namespace ballast::wire {
namespace {

namespace mav = drivers::mavlink;
using nlohmann::json;

/// Every field of `defaults` given a distinct non-default value that fits its type.
json distinct_values(const nlohmann::ordered_json& defaults) {
  json out = json::object();
  int k = 0;
  auto value_for = [&](const json& d) -> json {
    ++k;
    if (d.is_string() && (d == "NaN" || d == "inf" || d == "-inf")) return 0.25 * k;
    if (d.is_string()) return "ballast " + std::to_string(k);
    if (d.is_number_float()) return 0.5 * k + 0.25;  // exact in float
    return (k * 7) % 120 + 1;                        // fits every integer type, signed or not
  };
  for (const auto& [name, d] : defaults.items()) {
    if (d.is_array()) {
      json a = json::array();
      for (const auto& e : d) a.push_back(value_for(e));
      out[name] = a;
    } else {
      out[name] = value_for(d);
    }
  }
  return out;
}

std::vector<std::uint8_t> frame_of(const MavlinkMessageCodec& codec, const json& fields, std::uint8_t seq = 0) {
  auto payload = codec.from_json(fields);
  EXPECT_TRUE(payload.ok()) << codec.name << ": " << (payload.ok() ? "" : payload.error().message);
  if (!payload.ok()) return {};
  std::vector<std::uint8_t> frame(mav::kMaxFrameBytes);
  mav::FrameHeader header;
  header.seq = seq;
  header.sysid = 42;
  header.compid = 191;
  frame.resize(mav::encode_frame(codec.id, codec.crc_extra, *payload, header, frame));
  return frame;
}

TEST(MavlinkJson, CodecTableMatchesTheDriver) {
  ASSERT_EQ(mavlink_codecs().size(), 11U);
  for (const auto& c : mavlink_codecs()) {
    std::uint8_t extra = 0;
    std::uint8_t length = 0;
    ASSERT_TRUE(mav::message_info(c.id, extra, length)) << c.name;
    EXPECT_EQ(extra, c.crc_extra) << c.name;
    EXPECT_EQ(length, c.length) << c.name;
    EXPECT_EQ(find_mavlink_codec(c.name), &c);
  }
  // And the driver knows no message the tool cannot show.
  for (std::uint32_t id = 0; id < 70'000; ++id) {
    std::uint8_t extra = 0;
    std::uint8_t length = 0;
    if (mav::message_info(id, extra, length)) {
      EXPECT_NE(find_mavlink_codec(id), nullptr) << "id " << id;
    }
  }
  EXPECT_EQ(find_mavlink_codec("heartbeat"), find_mavlink_codec(0U));
}

TEST(MavlinkJson, EncodeThenDecodeRoundTripsEveryMessage) {
  for (const auto& c : mavlink_codecs()) {
    const std::vector<std::uint8_t> zero(c.length, 0);
    const json fields = distinct_values(c.to_json(zero.data()));
    const auto frame = frame_of(c, fields, 9);
    ASSERT_FALSE(frame.empty()) << c.name;
    std::vector<MavlinkLogEntry> entries;
    const auto stats =
        read_mavlink_log(frame, MavlinkLogFormat::kRaw, [&](const MavlinkLogEntry& e) { entries.push_back(e); });
    ASSERT_EQ(stats.messages, 1U) << c.name;
    ASSERT_EQ(entries.size(), 1U);
    EXPECT_EQ(entries[0].frame.msgid, c.id);
    EXPECT_EQ(entries[0].frame.seq, 9);
    EXPECT_EQ(entries[0].frame.sysid, 42);
    EXPECT_EQ(entries[0].frame.compid, 191);
    EXPECT_EQ(json(c.to_json(entries[0].frame.payload.data())), fields) << c.name;
  }
}

TEST(MavlinkJson, EncodeRefusesUnknownFieldsWrongTypesAndOutOfRangeValues) {
  const MavlinkMessageCodec* hb = find_mavlink_codec("HEARTBEAT");
  ASSERT_NE(hb, nullptr);
  auto unknown = hb->from_json(json{{"typo", 1}});
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.error().message.find("no field 'typo' (fields: type, autopilot"), std::string::npos);
  auto range = hb->from_json(json{{"type", 300}});
  ASSERT_FALSE(range.ok());
  EXPECT_NE(range.error().message.find("field 'type': out of range"), std::string::npos) << range.error().message;
  auto negative = hb->from_json(json{{"custom_mode", -1}});
  ASSERT_FALSE(negative.ok());
  EXPECT_NE(negative.error().message.find("field 'custom_mode'"), std::string::npos);
  auto type = find_mavlink_codec("ATTITUDE")->from_json(json{{"roll", "fast"}});
  ASSERT_FALSE(type.ok());
  EXPECT_NE(type.error().message.find("field 'roll': expected a number"), std::string::npos);
  auto text = find_mavlink_codec("STATUSTEXT")->from_json(json{{"text", std::string(51, 'x')}});
  ASSERT_FALSE(text.ok());
  EXPECT_NE(text.error().message.find("longer than 50"), std::string::npos);
  EXPECT_FALSE(hb->from_json(json::array()).ok());
}

/// A .tlog of `count` frames cycling through every known message, plus one message the driver does not know.
struct Tlog {
  std::vector<std::uint8_t> bytes;
  std::vector<std::size_t> frame_offsets;  // of each frame's 0xFD
  std::size_t known = 0;
};

Tlog make_tlog(std::size_t count) {
  Tlog t;
  const auto codecs = mavlink_codecs();
  std::uint64_t time_us = 1'700'000'000'000'000ULL;
  for (std::size_t i = 0; i < count; ++i) {
    std::vector<std::uint8_t> frame;
    if (i == count / 2) {
      // PARAM_VALUE (id 22), which the driver does not know: listed by id, checksum unverifiable.
      frame = {0xFD, 4, 0, 0, static_cast<std::uint8_t>(i), 1, 1, 22, 0, 0, 0xAA, 0xBB, 0xCC, 0xDD, 0x12, 0x34};
    } else {
      const auto& c = codecs[i % codecs.size()];
      const std::vector<std::uint8_t> zero(c.length, 0);
      frame = frame_of(c, distinct_values(c.to_json(zero.data())), static_cast<std::uint8_t>(i));
      ++t.known;
    }
    t.frame_offsets.push_back(t.bytes.size() + 8);
    append_tlog_record(time_us, frame, t.bytes);
    time_us += 20'000;
  }
  return t;
}

TEST(MavlinkLog, TlogDecodesEveryFrameWithItsTime) {
  const Tlog t = make_tlog(40);
  std::vector<MavlinkLogEntry> entries;
  const auto s = read_mavlink_log(t.bytes, MavlinkLogFormat::kTlog, [&](const auto& e) { entries.push_back(e); });
  EXPECT_EQ(s.messages, t.known);
  EXPECT_EQ(s.unknown, 1U);
  EXPECT_EQ(s.bad_crc + s.garbage_bytes + s.truncated_tail, 0U);
  ASSERT_EQ(entries.size(), 40U);
  EXPECT_EQ(entries[0].time_us, 1'700'000'000'000'000ULL);
  EXPECT_EQ(entries[39].time_us, 1'700'000'000'000'000ULL + 39 * 20'000);
  EXPECT_EQ(entries[20].kind, MavlinkLogEntry::Kind::kUnknown);
  EXPECT_EQ(entries[20].frame.msgid, 22U);
  for (std::size_t i = 0; i < entries.size(); ++i) EXPECT_EQ(entries[i].offset, t.frame_offsets[i]);
}

TEST(MavlinkLog, TlogWithACorruptedByteCountsOneBadCrcAndDecodesTheRest) {
  Tlog t = make_tlog(40);
  t.bytes[t.frame_offsets[7] + mav::kHeaderBytes + 1] ^= 0x5A;  // a payload byte of frame 7
  std::vector<MavlinkLogEntry> entries;
  const auto s = read_mavlink_log(t.bytes, MavlinkLogFormat::kTlog, [&](const auto& e) { entries.push_back(e); });
  EXPECT_EQ(s.bad_crc, 1U);
  EXPECT_EQ(s.messages, t.known - 1);
  EXPECT_EQ(s.unknown, 1U);
  EXPECT_EQ(s.garbage_bytes, 0U);
  ASSERT_EQ(entries.size(), 40U);
  EXPECT_EQ(entries[7].kind, MavlinkLogEntry::Kind::kBadCrc);
  EXPECT_EQ(entries[7].offset, t.frame_offsets[7]);
}

TEST(MavlinkLog, CorruptedLengthByteCostsOnlyThatFrame) {
  Tlog t = make_tlog(40);
  t.bytes[t.frame_offsets[5] + 1] ^= 0x03;  // frame 5's length: the framing after it is off
  const auto s = read_mavlink_log(t.bytes, MavlinkLogFormat::kTlog, [](const auto&) {});
  EXPECT_EQ(s.messages, t.known - 1) << "every other frame still decodes";
  EXPECT_EQ(s.unknown, 1U);
  EXPECT_GT(s.garbage_bytes, 0U) << "frame 5 could not be framed: its bytes are skipped and counted";
}

TEST(MavlinkLog, RawStreamWithGarbageAndATruncatedTail) {
  const Tlog t = make_tlog(12);
  std::vector<std::uint8_t> raw{0x00, 0x13, 0xFD, 0x37};  // line noise, with a false start
  std::size_t frames = 0;
  for (std::size_t i = 0; i < t.frame_offsets.size(); ++i) {
    const std::size_t begin = t.frame_offsets[i];
    const std::size_t end = i + 1 < t.frame_offsets.size() ? t.frame_offsets[i + 1] - 8 : t.bytes.size();
    raw.insert(raw.end(), t.bytes.begin() + static_cast<std::ptrdiff_t>(begin),
               t.bytes.begin() + static_cast<std::ptrdiff_t>(end));
    ++frames;
  }
  const std::size_t whole = raw.size();
  raw.insert(raw.end(), raw.begin() + 4, raw.begin() + 4 + 9);  // the start of another frame, cut off
  const auto s = read_mavlink_log(raw, MavlinkLogFormat::kRaw, [](const auto&) {});
  EXPECT_EQ(s.messages + s.unknown, frames);
  EXPECT_EQ(s.garbage_bytes, 4U);
  EXPECT_EQ(s.truncated_tail, raw.size() - whole);
}

TEST(MavlinkLog, Mavlink1FramesAreListedNotDecoded) {
  // HEARTBEAT as MAVLink 1: 0xFE len seq sys comp msgid payload crc (CRC_EXTRA 50).
  std::vector<std::uint8_t> v1{0xFE, 9, 0, 1, 1, 0, 0, 0, 0, 0, 2, 12, 0, 0, 3};
  std::uint16_t crc = mav::crc_mcrf4xx(std::span<const std::uint8_t>(v1.data() + 1, 5 + 9));
  crc = mav::crc_accumulate(50, crc);
  v1.push_back(static_cast<std::uint8_t>(crc));
  v1.push_back(static_cast<std::uint8_t>(crc >> 8));
  std::vector<MavlinkLogEntry> entries;
  const auto s = read_mavlink_log(v1, MavlinkLogFormat::kRaw, [&](const auto& e) { entries.push_back(e); });
  EXPECT_EQ(s.mavlink1, 1U);
  ASSERT_EQ(entries.size(), 1U);
  EXPECT_EQ(entries[0].kind, MavlinkLogEntry::Kind::kMavlink1);
}

}  // namespace
}  // namespace ballast::wire

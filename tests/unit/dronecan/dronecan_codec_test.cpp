#include "drivers/autopilot/dronecan_codec.hpp"

#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include "drivers/autopilot/dronecan_messages.hpp"
#include "drivers/autopilot/dronecan_node.hpp"
#include "support/alloc_counter.hpp"

namespace ballast::drivers::dronecan {
namespace {

TEST(DroneCanCrc, CcittFalseCheckValueIs0x29B1) {
  const char* s = "123456789";
  EXPECT_EQ(crc16_ccitt_false(std::span(reinterpret_cast<const std::uint8_t*>(s), 9)), 0x29B1);
}

TEST(DroneCanCrc, SignatureSeedsMatchLibcanardGoldenValues) {
  // Seeds (CRC of the signature alone) from libcanard's v0 test vectors.
  EXPECT_EQ(crc_add_signature(0xFFFF, BatteryInfo::kSignature), 0xF674);
  EXPECT_EQ(crc_add_signature(0xFFFF, EscStatus::kSignature), 0x1591);
  EXPECT_EQ(crc_add_signature(0xFFFF, 0xD8A7486238EC3AF3ULL), 0x5E37);
}

TEST(DroneCanId, MessageIdFieldsArePlacedPerSpec) {
  CanId id;
  id.priority = 16;
  id.data_type_id = NodeStatus::kId;
  id.source = 125;
  // 16 << 24 | 341 << 8 | 0 << 7 | 125
  EXPECT_EQ(encode_id(id), 0x1001557DU);
  const CanId back = decode_id(0x1001557DU);
  EXPECT_EQ(back.priority, 16);
  EXPECT_EQ(back.data_type_id, 341);
  EXPECT_FALSE(back.service);
  EXPECT_EQ(back.source, 125);
}

TEST(DroneCanId, ServiceIdFieldsArePlacedPerSpec) {
  CanId id;
  id.priority = 30;
  id.service = true;
  id.data_type_id = 1;  // GetNodeInfo
  id.request = true;
  id.destination = 42;
  id.source = 10;
  // 30 << 24 | 1 << 16 | 1 << 15 | 42 << 8 | 1 << 7 | 10
  EXPECT_EQ(encode_id(id), 0x1E01AA8AU);
  const CanId back = decode_id(0x1E01AA8AU);
  EXPECT_TRUE(back.service);
  EXPECT_TRUE(back.request);
  EXPECT_EQ(back.destination, 42);
  EXPECT_EQ(back.data_type_id, 1);
  EXPECT_EQ(back.source, 10);
}

TEST(DroneCanTail, BitsAreStartEndToggleTransferId) {
  EXPECT_EQ(tail_byte(true, true, false, 5), 0xC5);
  EXPECT_EQ(tail_byte(true, false, false, 0), 0x80);
  EXPECT_EQ(tail_byte(false, false, true, 31), 0x3F);
  EXPECT_EQ(tail_byte(false, true, true, 33), 0x61) << "transfer id is 5 bits";
}

TEST(DroneCanTransfer, ZeroBatteryInfoSplitsIntoTheCapturedFrames) {
  // A BatteryInfo of 23 zero bytes, as captured from a power module: CRC 0xE938, four frames with tails
  // 0x80 (start, toggle 0), 0x20 (toggle 1), 0x00, 0x60 (end, toggle 1).
  const std::vector<std::uint8_t> payload(23, 0);
  std::array<can_frame, 8> frames{};
  CanId id;
  id.data_type_id = BatteryInfo::kId;
  id.source = 10;
  ASSERT_EQ(encode_transfer(id, BatteryInfo::kSignature, 0, payload, frames), 4U);
  EXPECT_EQ(frames[0].data[0], 0x38);
  EXPECT_EQ(frames[0].data[1], 0xE9);
  EXPECT_EQ(frames[0].data[7], 0x80);
  EXPECT_EQ(frames[1].data[7], 0x20);
  EXPECT_EQ(frames[2].data[7], 0x00);
  EXPECT_EQ(frames[3].can_dlc, 5);
  EXPECT_EQ(frames[3].data[4], 0x60);
  for (const auto& f : frames) {
    if (f.can_dlc == 0) break;
    EXPECT_NE(f.can_id & CAN_EFF_FLAG, 0U);
  }
}

std::vector<can_frame> transfer_frames(std::span<const std::uint8_t> payload, std::uint8_t tid,
                                       std::uint8_t source = 10, std::uint16_t type = BatteryInfo::kId,
                                       std::uint64_t signature = BatteryInfo::kSignature) {
  std::vector<can_frame> frames(40);
  CanId id;
  id.data_type_id = type;
  id.source = source;
  frames.resize(encode_transfer(id, signature, tid, payload, frames));
  return frames;
}

std::vector<std::uint8_t> counting_payload(std::size_t n) {
  std::vector<std::uint8_t> p(n);
  for (std::size_t i = 0; i < n; ++i) p[i] = static_cast<std::uint8_t>(i * 7 + 1);
  return p;
}

TEST(DroneCanReassembler, SingleAndMultiFrameTransfersOfEveryLengthRoundTrip) {
  Reassembler r(&accepted_signature);
  for (std::size_t n = 0; n <= 60; ++n) {
    const auto payload = counting_payload(n);
    const auto frames = transfer_frames(payload, static_cast<std::uint8_t>(n & 0x1F));
    ASSERT_EQ(frames.size(), n <= 7 ? 1U : (n + 2 + 6) / 7) << n;
    Transfer t;
    bool done = false;
    for (std::size_t k = 0; k < frames.size(); ++k) {
      const bool completed = r.accept(frames[k], static_cast<TimeNs>(n), t);
      ASSERT_EQ(completed, k + 1 == frames.size()) << "length " << n << " frame " << k;
      done = completed;
    }
    ASSERT_TRUE(done);
    ASSERT_EQ(t.payload.size(), n);
    EXPECT_TRUE(std::equal(t.payload.begin(), t.payload.end(), payload.begin())) << n;
    EXPECT_EQ(t.transfer_id, n & 0x1F);
    EXPECT_EQ(t.id.source, 10);
  }
  EXPECT_EQ(r.stats().bad_crc + r.stats().toggle_errors + r.stats().missing_start, 0U);
}

TEST(DroneCanReassembler, CorruptPayloadFailsTheCrc) {
  Reassembler r(&accepted_signature);
  auto frames = transfer_frames(counting_payload(30), 3);
  frames[2].data[1] ^= 0x08;
  Transfer t;
  for (const auto& f : frames) EXPECT_FALSE(r.accept(f, 0, t));
  EXPECT_EQ(r.stats().bad_crc, 1U);
}

TEST(DroneCanReassembler, LostMiddleFrameIsAToggleError) {
  Reassembler r(&accepted_signature);
  auto frames = transfer_frames(counting_payload(30), 3);
  frames.erase(frames.begin() + 2);
  Transfer t;
  for (const auto& f : frames) EXPECT_FALSE(r.accept(f, 0, t));
  EXPECT_EQ(r.stats().toggle_errors, 1U);
  EXPECT_GE(r.stats().missing_start, 1U) << "the frames after the gap have no transfer to join";
}

TEST(DroneCanReassembler, ContinuationWithoutStartIsCounted) {
  Reassembler r(&accepted_signature);
  const auto frames = transfer_frames(counting_payload(30), 3);
  Transfer t;
  EXPECT_FALSE(r.accept(frames[1], 0, t));
  EXPECT_EQ(r.stats().missing_start, 1U);
}

TEST(DroneCanReassembler, StaleTransferTimesOut) {
  Reassembler r(&accepted_signature);
  const auto frames = transfer_frames(counting_payload(30), 3);
  Transfer t;
  EXPECT_FALSE(r.accept(frames[0], 0, t));
  EXPECT_FALSE(r.accept(frames[1], kTransferTimeoutNs + 1, t));
  EXPECT_EQ(r.stats().timeouts, 1U);
  EXPECT_EQ(r.stats().missing_start, 1U);
}

TEST(DroneCanReassembler, InterleavedTransfersFromTwoNodesBothComplete) {
  Reassembler r(&accepted_signature);
  const auto a = transfer_frames(counting_payload(40), 1, 10);
  const auto b = transfer_frames(counting_payload(25), 9, 11);
  Transfer t;
  int done = 0;
  for (std::size_t k = 0; k < std::max(a.size(), b.size()); ++k) {
    if (k < a.size() && r.accept(a[k], 0, t)) {
      ++done;
      EXPECT_EQ(t.id.source, 10);
    }
    if (k < b.size() && r.accept(b[k], 0, t)) {
      ++done;
      EXPECT_EQ(t.id.source, 11);
    }
  }
  EXPECT_EQ(done, 2);
}

TEST(DroneCanReassembler, RejectsStandardErrorEmptyAndUnknownFrames) {
  Reassembler r(&accepted_signature);
  Transfer t;
  can_frame f{};
  f.can_id = 0x123;  // 11-bit
  f.can_dlc = 1;
  EXPECT_FALSE(r.accept(f, 0, t));
  f.can_id = CAN_EFF_FLAG | CAN_ERR_FLAG | 0x40;
  EXPECT_FALSE(r.accept(f, 0, t));
  EXPECT_EQ(r.stats().not_extended, 2U);
  auto frames = transfer_frames(counting_payload(3), 0);
  frames[0].can_dlc = 0;
  EXPECT_FALSE(r.accept(frames[0], 0, t));
  EXPECT_EQ(r.stats().empty_frames, 1U);
  const auto unknown = transfer_frames(counting_payload(3), 0, 10, 1063, 0x1234);  // GNSS aux: not ours
  EXPECT_FALSE(r.accept(unknown[0], 0, t));
  EXPECT_EQ(r.stats().ignored_types, 1U);
}

TEST(DroneCanReassembler, EveryTruncatedFrameIsRejectedWithoutCrashing) {
  // Cutting a frame short turns a data byte into its "tail". That byte may happen to read as a
  // single-frame tail (single frames carry no CRC, by the protocol): such a transfer is then at most
  // 6 bytes, which no accepted multi-byte type decodes from. The 30-byte transfer never completes.
  Reassembler r(&accepted_signature);
  const auto frames = transfer_frames(counting_payload(30), 3);
  Transfer t;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    for (std::uint8_t dlc = 0; dlc < frames[k].can_dlc; ++dlc) {
      can_frame f = frames[k];
      f.can_dlc = dlc;
      if (r.accept(f, 0, t)) {
        EXPECT_LT(t.payload.size(), 7U);
        BatteryInfo b;
        EXPECT_FALSE(BatteryInfo::decode(t.payload, b));
      }
    }
  }
  EXPECT_GT(r.stats().empty_frames, 0U) << "dlc 0 frames are counted";
  EXPECT_GT(r.stats().short_first_frame + r.stats().missing_start + r.stats().toggle_errors, 0U);
}

TEST(DroneCanReassembler, ReassemblyDoesNotAllocate) {
  Reassembler r(&accepted_signature);
  const auto frames = transfer_frames(counting_payload(50), 3);
  Transfer t;
  test::AllocationWindow window;
  int done = 0;
  for (int i = 0; i < 1000; ++i) {
    for (const auto& f : frames) done += r.accept(f, i, t) ? 1 : 0;
  }
  EXPECT_EQ(window.allocations(), 0U);
  EXPECT_EQ(done, 1000);
}

}  // namespace
}  // namespace ballast::drivers::dronecan

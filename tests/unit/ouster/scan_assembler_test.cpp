// Frame assembly rules with packets written by the emulator's writer for the trial OS0-64 (512×10, LEGACY)
// and the same unit switched to RNG19: gaps, duplicates, reordering, late packets, bad packets.
#include "drivers/ouster/scan_assembler.hpp"

#include <gtest/gtest.h>

#include "drivers/ouster/ouster_packet_writer.hpp"
#include "scan_sinks.hpp"
#include "support/alloc_counter.hpp"
#include "support/paths.hpp"

namespace ballast::drivers::ouster {
namespace {

class ScanAssemblerTest : public ::testing::TestWithParam<LidarProfile> {
 protected:
  void SetUp() override {
    auto loaded = load_metadata(test::shared_data_dir() / "ouster" / "rmf_os0_64.json");
    ASSERT_TRUE(loaded.ok());
    info = loaded.value();
    info.profile = GetParam();
    source.reset(info.beams, info.columns_per_frame);
    writer.emplace(info);
  }

  // A synthetic frame: range encodes (ring, column) so any misplacement shows.
  void make_frame(std::uint32_t frame_id) {
    source.frame_id = frame_id;
    for (std::size_t c = 0; c < source.columns; ++c) {
      source.column_stamp_ns[c] =
          1'000'000'000 + static_cast<TimeNs>(frame_id) * 100'000'000 + static_cast<TimeNs>(c) * 195'312;
      source.column_valid[c] = 1;
      for (std::size_t r = 0; r < source.rings; ++r) {
        const std::size_t i = source.index(r, c);
        source.range_mm[i] = static_cast<std::uint32_t>(1000 + r * 600 + c);
        source.reflectivity[i] = static_cast<std::uint16_t>((r + c) % 251);
        source.signal[i] = static_cast<std::uint16_t>(r * 7 + c);
        source.near_ir[i] = static_cast<std::uint16_t>(c * 3 + r);
      }
    }
  }

  std::vector<std::uint8_t> packet(std::uint16_t index) {
    std::vector<std::uint8_t> out(writer->layout().packet_bytes);
    EXPECT_EQ(writer->write_lidar_packet(source, static_cast<std::uint16_t>(index * info.columns_per_packet), out),
              out.size());
    return out;
  }

  void expect_same_pixels(const LidarScan& got, std::size_t column) {
    for (std::size_t r = 0; r < got.rings; ++r) {
      const std::size_t i = got.index(r, column);
      ASSERT_EQ(got.range_mm[i], source.range_mm[i]) << "ring " << r << " column " << column;
      ASSERT_EQ(got.reflectivity[i], source.reflectivity[i]);
      ASSERT_EQ(got.signal[i], source.signal[i]);
      ASSERT_EQ(got.near_ir[i], source.near_ir[i]);
    }
    ASSERT_EQ(got.column_stamp_ns[column], source.column_stamp_ns[column]);
  }

  SensorInfo info;
  LidarScan source;
  std::optional<PacketWriter> writer;
};

TEST_P(ScanAssemblerTest, CompleteFrameIsDeliveredOnItsLastPacket) {
  test::FixedScanSink<2> sink(info.beams, info.columns_per_frame);
  ScanAssembler a(info, sink);
  make_frame(7);
  for (std::uint16_t k = 0; k < 32; ++k) {
    EXPECT_EQ(sink.published(), 0U);
    ASSERT_EQ(a.add_packet(packet(k)), PacketError::kNone);
  }
  ASSERT_EQ(sink.published(), 1U);
  const LidarScan& got = *sink.last();
  EXPECT_EQ(got.frame_id, 7U);
  EXPECT_TRUE(got.complete());
  EXPECT_EQ(got.stamp_ns, source.column_stamp_ns[0]);
  for (std::size_t c = 0; c < got.columns; ++c) expect_same_pixels(got, c);
  // Points come from the table.
  EXPECT_EQ(got.points_sensor[got.index(3, 9)], a.lut().point(3, 9, source.range_mm[source.index(3, 9)]));
}

TEST_P(ScanAssemblerTest, LostPacketsGiveAFlaggedIncompleteScanOnTheNextFrame) {
  test::FixedScanSink<2> sink(info.beams, info.columns_per_frame);
  ScanAssembler a(info, sink);
  make_frame(1);
  for (std::uint16_t k = 0; k < 32; ++k) {
    if (k == 5 || k == 6) continue;  // two packets lost: 32 columns
    (void)a.add_packet(packet(k));
  }
  EXPECT_EQ(sink.published(), 0U) << "not complete yet: wait for the next frame";
  make_frame(2);
  (void)a.add_packet(packet(0));
  ASSERT_EQ(sink.published(), 1U);
  const LidarScan& got = *sink.last();
  EXPECT_EQ(got.frame_id, 1U);
  EXPECT_EQ(got.missing_columns, 32U);
  EXPECT_FALSE(got.complete());
  for (std::size_t c = 80; c < 112; ++c) EXPECT_EQ(got.column_valid[c], 0) << c;
  EXPECT_EQ(got.column_valid[79], 1);
  EXPECT_EQ(got.column_valid[112], 1);
  EXPECT_TRUE(std::isnan(got.points_sensor[got.index(0, 90)].x()));
  EXPECT_EQ(a.stats().scans_incomplete, 1U);
  EXPECT_EQ(a.stats().missing_columns, 32U);
}

TEST_P(ScanAssemblerTest, DuplicatePacketIsCountedAndFirstCopyKept) {
  test::FixedScanSink<2> sink(info.beams, info.columns_per_frame);
  ScanAssembler a(info, sink);
  make_frame(3);
  const auto first = packet(4);
  (void)a.add_packet(first);
  source.range_mm[source.index(0, 64)] = 4242;  // a different copy of the same columns
  (void)a.add_packet(packet(4));
  EXPECT_EQ(a.stats().columns_duplicate, 16U);
  a.flush();
  ASSERT_EQ(sink.published(), 1U);
  EXPECT_NE(sink.last()->range_mm[sink.last()->index(0, 64)], 4242U);
}

TEST_P(ScanAssemblerTest, OutOfOrderPacketsAreCountedAndStillStored) {
  test::FixedScanSink<2> sink(info.beams, info.columns_per_frame);
  ScanAssembler a(info, sink);
  make_frame(4);
  std::vector<std::uint16_t> order;
  for (std::uint16_t k = 0; k < 32; ++k) order.push_back(k);
  std::swap(order[10], order[11]);
  for (std::uint16_t k : order) (void)a.add_packet(packet(k));
  ASSERT_EQ(sink.published(), 1U);
  EXPECT_TRUE(sink.last()->complete());
  EXPECT_EQ(a.stats().columns_out_of_order, 1U) << "one backwards step in measurement id";
  for (std::size_t c = 160; c < 192; ++c) expect_same_pixels(*sink.last(), c);
}

TEST_P(ScanAssemblerTest, PacketOfADeliveredFrameIsLate) {
  test::FixedScanSink<2> sink(info.beams, info.columns_per_frame);
  ScanAssembler a(info, sink);
  make_frame(10);
  for (std::uint16_t k = 0; k < 32; ++k) (void)a.add_packet(packet(k));
  ASSERT_EQ(sink.published(), 1U);
  (void)a.add_packet(packet(3));  // frame 10 again
  EXPECT_EQ(a.stats().packets_late, 1U);
  EXPECT_EQ(sink.published(), 1U) << "a late packet must not open a new scan";
  make_frame(11);
  (void)a.add_packet(packet(0));
  make_frame(10);
  (void)a.add_packet(packet(1));  // older than the frame in progress
  EXPECT_EQ(a.stats().packets_late, 2U);
}

TEST_P(ScanAssemblerTest, FrameIdJumpCountsSkippedFramesAndRestartIsAccepted) {
  test::FixedScanSink<2> sink(info.beams, info.columns_per_frame);
  ScanAssembler a(info, sink);
  make_frame(100);
  (void)a.add_packet(packet(0));
  make_frame(104);
  (void)a.add_packet(packet(0));
  EXPECT_EQ(a.stats().frames_skipped, 3U);
  make_frame(0);  // sensor restarted: far behind, not late
  (void)a.add_packet(packet(0));
  EXPECT_EQ(a.stats().packets_late, 0U);
  EXPECT_EQ(sink.published(), 2U);
}

TEST_P(ScanAssemblerTest, RejectsEveryTruncationAndAnOversizePacket) {
  test::FixedScanSink<2> sink(info.beams, info.columns_per_frame);
  ScanAssembler a(info, sink);
  make_frame(1);
  auto p = packet(0);
  std::uint64_t offered = 0;
  for (std::size_t len = 0; len < p.size(); len += (len < 64 ? 1 : 97)) {
    EXPECT_EQ(a.add_packet(std::span(p.data(), len)), PacketError::kWrongSize) << len;
    ++offered;
  }
  p.push_back(0);
  EXPECT_EQ(a.add_packet(p), PacketError::kWrongSize);
  EXPECT_EQ(a.stats().packets_wrong_size, offered + 1);
  EXPECT_EQ(a.stats().columns, 0U);
}

TEST_P(ScanAssemblerTest, InvalidColumnStatusLeavesTheColumnMissing) {
  test::FixedScanSink<2> sink(info.beams, info.columns_per_frame);
  ScanAssembler a(info, sink);
  make_frame(5);
  source.column_valid[17] = 0;
  for (std::uint16_t k = 0; k < 32; ++k) (void)a.add_packet(packet(k));
  a.flush();
  ASSERT_EQ(sink.published(), 1U);
  EXPECT_EQ(sink.last()->missing_columns, 1U);
  EXPECT_EQ(sink.last()->column_valid[17], 0);
  EXPECT_EQ(a.stats().columns_invalid_status, 1U);
}

TEST_P(ScanAssemblerTest, MeasurementIdBeyondTheFrameIsRejected) {
  test::FixedScanSink<2> sink(info.beams, info.columns_per_frame);
  ScanAssembler a(info, sink);
  make_frame(5);
  auto p = packet(0);
  const PacketLayout& l = a.layout();
  // Column 2's measurement id := 600 (≥ 512).
  std::uint8_t* mid = p.data() + l.packet_header_bytes + 2 * l.column_bytes + 8;
  mid[0] = 600 & 0xFF;
  mid[1] = 600 >> 8;
  (void)a.add_packet(p);
  EXPECT_EQ(a.stats().columns_bad_measurement_id, 1U);
  EXPECT_EQ(a.stats().columns, 15U);
}

TEST_P(ScanAssemblerTest, NoFreeScanDropsTheFrameAndCountsIt) {
  test::FixedScanSink<2> sink(info.beams, info.columns_per_frame);
  ScanAssembler a(info, sink);
  sink.set_exhausted(true);
  make_frame(5);
  for (std::uint16_t k = 0; k < 32; ++k) (void)a.add_packet(packet(k));
  EXPECT_EQ(a.stats().frames_dropped_no_buffer, 1U);
  EXPECT_EQ(sink.published(), 0U);
  sink.set_exhausted(false);
  make_frame(6);
  for (std::uint16_t k = 0; k < 32; ++k) (void)a.add_packet(packet(k));
  EXPECT_EQ(sink.published(), 1U);
}

TEST_P(ScanAssemblerTest, WrongShapeScanIsReturnedNotResized) {
  test::FixedScanSink<1> sink(32, info.columns_per_frame);
  ScanAssembler a(info, sink);
  make_frame(5);
  (void)a.add_packet(packet(0));
  EXPECT_EQ(a.stats().scans_wrong_shape, 1U);
  EXPECT_EQ(sink.last()->rings, 32) << "handed back untouched";
}

TEST_P(ScanAssemblerTest, ResetStateDeliversThePartialScanAndForgetsFrames) {
  test::FixedScanSink<2> sink(info.beams, info.columns_per_frame);
  ScanAssembler a(info, sink);
  make_frame(10);
  for (std::uint16_t k = 0; k < 32; ++k) (void)a.add_packet(packet(k));
  (void)a.add_packet(packet(0));  // late
  EXPECT_EQ(a.stats().packets_late, 1U);
  make_frame(11);
  (void)a.add_packet(packet(0));
  a.reset_state();
  EXPECT_EQ(sink.published(), 2U) << "the frame-11 scan in progress is handed back";
  EXPECT_EQ(a.stats().packets, 0U);
  make_frame(10);  // after a reset, frame 10 is new again, not late
  for (std::uint16_t k = 0; k < 32; ++k) (void)a.add_packet(packet(k));
  EXPECT_EQ(a.stats().packets_late, 0U);
  EXPECT_EQ(sink.published(), 3U);
  EXPECT_TRUE(sink.last()->complete());
}

TEST_P(ScanAssemblerTest, AssemblingManyFramesDoesNotAllocate) {
  test::FixedScanSink<3> sink(info.beams, info.columns_per_frame);
  ScanAssembler a(info, sink);
  constexpr int kFrames = 20;
  std::vector<std::vector<std::uint8_t>> packets;
  for (int f = 0; f < kFrames; ++f) {
    make_frame(static_cast<std::uint32_t>(f));
    for (std::uint16_t k = 0; k < 32; ++k) packets.push_back(packet(k));
  }
  test::AllocationWindow window;
  for (const auto& p : packets) (void)a.add_packet(p);
  EXPECT_EQ(window.allocations(), 0U);
  EXPECT_EQ(sink.published(), 20U);
}

INSTANTIATE_TEST_SUITE_P(Profiles, ScanAssemblerTest,
                         ::testing::Values(LidarProfile::kLegacy, LidarProfile::kRng19Rfl8Sig16Nir16),
                         [](const auto& p) {
                           return std::string(p.param == LidarProfile::kLegacy ? "Legacy" : "Rng19");
                         });

TEST(OusterPacketLayout, SizesMatchDesignForSixtyFourBeams) {
  SensorInfo info;
  info.beams = 64;
  info.columns_per_packet = 16;
  info.profile = LidarProfile::kLegacy;
  EXPECT_EQ(PacketLayout::for_sensor(info).packet_bytes, 12608U);
  info.profile = LidarProfile::kRng19Rfl8Sig16Nir16;
  EXPECT_EQ(PacketLayout::for_sensor(info).packet_bytes, 12544U);
}

TEST(OusterPacketLayout, Rng19PacketOfWrongTypeIsRejected) {
  auto loaded = load_metadata(test::shared_data_dir() / "ouster" / "OS-2-128-U1_v2.3.0_1024x10.json");
  ASSERT_TRUE(loaded.ok());
  test::FixedScanSink<1> sink(loaded->beams, loaded->columns_per_frame);
  ScanAssembler a(*loaded, sink);
  std::vector<std::uint8_t> p(a.layout().packet_bytes, 0);
  p[0] = 2;
  EXPECT_EQ(a.add_packet(p), PacketError::kBadPacketType);
  EXPECT_EQ(a.stats().packets_bad_type, 1U);
}

TEST(OusterPacketWriter, PacketPeriodMatchesColumnRate) {
  SensorInfo info;
  info.beams = 64;
  info.columns_per_frame = 512;
  info.columns_per_packet = 16;
  info.frequency_hz = 10;
  // 512 columns / 16 = 32 packets per 100 ms → 3.125 ms.
  EXPECT_EQ(PacketWriter(info).packet_period_ns(), 3'125'000);
}

}  // namespace
}  // namespace ballast::drivers::ouster

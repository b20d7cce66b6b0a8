// The parser against real sensors: one-frame captures from a 32-beam LEGACY unit and a 128-beam
// RNG19_RFL8_SIG16_NIR16 unit (shared/data/ouster, from the Ouster SDK's test data).
#include <cmath>

#include <gtest/gtest.h>

#include "drivers/ouster/ouster_packet_writer.hpp"
#include "drivers/ouster/scan_assembler.hpp"
#include "pcap_records.hpp"
#include "scan_sinks.hpp"
#include "support/paths.hpp"

namespace ballast::drivers::ouster {
namespace {

struct Capture {
  SensorInfo info;
  std::vector<test::UdpRecord> records;
};

Capture load(const std::string& stem) {
  const auto dir = test::shared_data_dir() / "ouster";
  auto info = load_metadata(dir / (stem + ".json"));
  EXPECT_TRUE(info.ok()) << (info.ok() ? "" : info.error().message);
  return {info.ok() ? info.value() : SensorInfo{}, test::read_pcap_udp(dir / (stem + ".pcap"))};
}

// Checks that a decoded scan is physically consistent: each point is at its measured range from
// the beam origin (to within the beam offset), every column is stamped, stamps advance at the column rate.
void expect_consistent_scan(const LidarScan& scan, const SensorInfo& info) {
  const Eigen::Vector3f t(static_cast<float>(info.lidar_to_sensor[3] * 1e-3),
                          static_cast<float>(info.lidar_to_sensor[7] * 1e-3),
                          static_cast<float>(info.lidar_to_sensor[11] * 1e-3));
  const float n_m = static_cast<float>(info.lidar_origin_to_beam_origin_mm * 1e-3);
  std::size_t returns = 0;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    if (scan.range_mm[i] == 0) {
      EXPECT_TRUE(std::isnan(scan.points_sensor[i].x())) << "pixel " << i << " has no return but a point";
      continue;
    }
    ++returns;
    const float r_m = static_cast<float>(scan.range_mm[i]) * 1e-3f;
    const float d = (scan.points_sensor[i] - t).norm();
    ASSERT_LE(std::abs(d - r_m), 2 * n_m + 1e-4f) << "pixel " << i;
  }
  EXPECT_GT(returns, scan.size() / 4) << "a real indoor/outdoor frame has returns on most pixels";
  const double column_period_ns = 1e9 / (info.frequency_hz * info.columns_per_frame);
  for (std::size_t c = 1; c < scan.columns; ++c) {
    const double dt = static_cast<double>(scan.column_stamp_ns[c] - scan.column_stamp_ns[c - 1]);
    ASSERT_NEAR(dt, column_period_ns, column_period_ns * 0.2) << "column " << c;
  }
  EXPECT_EQ(scan.stamp_ns, scan.column_stamp_ns[0]);
}

TEST(OusterRealCapture, Legacy32BeamFrameAssemblesComplete) {
  Capture cap = load("OS-1-32-G_v2.1.1_1024x10");
  ASSERT_EQ(cap.records.size(), 64U);
  test::FixedScanSink<2> sink(cap.info.beams, cap.info.columns_per_frame);
  ScanAssembler assembler(cap.info, sink);
  EXPECT_EQ(assembler.layout().packet_bytes, 6464U);
  for (const auto& r : cap.records) {
    ASSERT_EQ(r.destination_port, 7502);
    ASSERT_EQ(assembler.add_packet(r.payload), PacketError::kNone);
  }
  ASSERT_EQ(sink.published(), 1U) << "the 64th packet completes the frame";
  const LidarScan& scan = *sink.last();
  EXPECT_EQ(scan.frame_id, 638U);
  EXPECT_EQ(scan.missing_columns, 0U);
  EXPECT_TRUE(scan.complete());
  const auto& s = assembler.stats();
  EXPECT_EQ(s.columns, 1024U);
  EXPECT_EQ(s.columns_invalid_status + s.columns_duplicate + s.columns_out_of_order + s.packets_wrong_size, 0U);
  expect_consistent_scan(scan, cap.info);
}

TEST(OusterRealCapture, Rng19128BeamFrameAndImuPacketsDecode) {
  Capture cap = load("OS-2-128-U1_v2.3.0_1024x10");
  test::FixedScanSink<2> sink(cap.info.beams, cap.info.columns_per_frame);
  ScanAssembler assembler(cap.info, sink);
  EXPECT_EQ(assembler.layout().packet_bytes, 24832U);
  std::size_t lidar = 0;
  std::size_t imu = 0;
  for (const auto& r : cap.records) {
    if (r.destination_port == cap.info.udp_port_lidar) {
      ++lidar;
      ASSERT_EQ(assembler.add_packet(r.payload), PacketError::kNone);
    } else if (r.destination_port == cap.info.udp_port_imu) {
      ++imu;
      OusterImuSample sample;
      ASSERT_TRUE(parse_imu_packet(r.payload, cap.info, sample));
      // At rest the accelerometer reads 1 g of specific force, mostly along +z; the gyro is small.
      EXPECT_NEAR(sample.accel_sensor_mps2.norm(), kStandardGravityMps2, 0.5);
      EXPECT_GT(sample.accel_sensor_mps2.z(), 9.0);
      // A few deg/s on this capture: in rad/s well below 0.2 (unconverted deg/s would read ~4).
      EXPECT_LT(sample.gyro_sensor_radps.norm(), 0.2);
      EXPECT_GT(sample.gyro_timestamp_ns, sample.sys_timestamp_ns);
    }
  }
  EXPECT_EQ(lidar, 64U);
  EXPECT_EQ(imu, 10U);
  ASSERT_EQ(sink.published(), 1U);
  const LidarScan& scan = *sink.last();
  EXPECT_EQ(scan.frame_id, 0x04EBU);
  EXPECT_TRUE(scan.complete());
  EXPECT_EQ(assembler.stats().packets_init_id_mismatch, 0U) << "the capture's init_id is the metadata's";
  expect_consistent_scan(scan, cap.info);
}

// Decode a real frame, re-encode it with the emulator's writer: the bytes the sensor sent come out again
// (every field the parser reads; the writer zeroes what the format marks unused).
void expect_writer_reproduces_capture(const std::string& stem) {
  Capture cap = load(stem);
  test::FixedScanSink<2> sink(cap.info.beams, cap.info.columns_per_frame);
  ScanAssembler assembler(cap.info, sink);
  std::vector<const test::UdpRecord*> lidar;
  for (const auto& r : cap.records) {
    if (r.destination_port != cap.info.udp_port_lidar) continue;
    lidar.push_back(&r);
    (void)assembler.add_packet(r.payload);
  }
  ASSERT_EQ(sink.published(), 1U);
  const LidarScan& scan = *sink.last();
  const PacketWriter writer(cap.info);
  const PacketLayout& layout = writer.layout();
  std::vector<std::uint8_t> out(layout.packet_bytes);
  std::size_t compared = 0;
  for (std::size_t k = 0; k < lidar.size(); ++k) {
    const auto first = static_cast<std::uint16_t>(k * cap.info.columns_per_packet);
    ASSERT_EQ(writer.write_lidar_packet(scan, first, out), layout.packet_bytes);
    const auto& original = lidar[k]->payload;
    const LidarPacketView a(layout, original);
    const LidarPacketView b(layout, out);
    for (std::size_t c = 0; c < layout.columns_per_packet; ++c) {
      const ColumnHeader ha = a.column(c, cap.info.columns_per_frame);
      const ColumnHeader hb = b.column(c, cap.info.columns_per_frame);
      ASSERT_EQ(ha.timestamp_ns, hb.timestamp_ns);
      ASSERT_EQ(ha.measurement_id, hb.measurement_id);
      ASSERT_EQ(ha.frame_id, hb.frame_id);
      ASSERT_EQ(ha.encoder_ticks, hb.encoder_ticks);
      ASSERT_EQ(ha.valid, hb.valid);
      for (std::size_t ring = 0; ring < layout.beams; ++ring) {
        const ChannelData ca = a.channel(c, ring);
        const ChannelData cb = b.channel(c, ring);
        ASSERT_EQ(ca.range_mm, cb.range_mm);
        ASSERT_EQ(ca.reflectivity, cb.reflectivity);
        ASSERT_EQ(ca.signal, cb.signal);
        ASSERT_EQ(ca.near_ir, cb.near_ir);
        ++compared;
      }
    }
    if (cap.info.profile != LidarProfile::kLegacy) {
      ASSERT_TRUE(std::equal(original.begin(), original.begin() + 12, out.begin())) << "packet header of packet " << k;
    }
  }
  EXPECT_EQ(compared, static_cast<std::size_t>(cap.info.beams) * cap.info.columns_per_frame);
}

TEST(OusterPacketWriter, ReproducesEveryFieldOfTheLegacyCapture) {
  expect_writer_reproduces_capture("OS-1-32-G_v2.1.1_1024x10");
}

TEST(OusterPacketWriter, ReproducesEveryFieldOfTheRng19Capture) {
  expect_writer_reproduces_capture("OS-2-128-U1_v2.3.0_1024x10");
}

TEST(OusterPacketWriter, ImuPacketRoundTrips) {
  Capture cap = load("OS-2-128-U1_v2.3.0_1024x10");
  for (const auto& r : cap.records) {
    if (r.destination_port != cap.info.udp_port_imu) continue;
    OusterImuSample s;
    ASSERT_TRUE(parse_imu_packet(r.payload, cap.info, s));
    std::array<std::uint8_t, kImuPacketBytes> out{};
    ASSERT_EQ(PacketWriter(cap.info).write_imu_packet(s, out), kImuPacketBytes);
    EXPECT_TRUE(std::equal(out.begin(), out.end(), r.payload.begin())) << "IMU bytes differ";
  }
}

}  // namespace
}  // namespace ballast::drivers::ouster

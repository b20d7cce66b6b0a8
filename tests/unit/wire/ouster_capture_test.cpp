// ballast-wire's Ouster decoding on the two real captures (shared/data/ouster): one complete frame each,
// consistent ids, ranges inside the sensor's limits, XYZ equal to an independent evaluation of the
// manual's formula on the raw packet fields, IMU packets reading gravity.
#include "wire/ouster_capture.hpp"

#include <cmath>
#include <map>
#include <numbers>
#include <set>

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include "drivers/io/bytes.hpp"
#include "drivers/ouster/ouster_metadata.hpp"
#include "support/paths.hpp"
#include "unit/ouster/pcap_records.hpp"
#include "wire/scan_files.hpp"
#include "wire_test_support.hpp"

namespace ballast::wire {
namespace {

namespace ouster = drivers::ouster;
using drivers::io::load_le;
using namespace test_support;

struct Decoded {
  ouster::SensorInfo info;
  OusterCaptureSummary summary;
  std::vector<LidarScan> frames;
  std::vector<ouster::OusterImuSample> imu;
};

Decoded decode(const std::string& stem) {
  Decoded d;
  auto info = ouster::load_metadata(metadata(stem));
  EXPECT_TRUE(info.ok()) << (info.ok() ? "" : info.error().message);
  if (!info.ok()) return d;
  d.info = info.value();
  OusterCaptureHandlers handlers;
  handlers.on_frame = [&](const LidarScan& scan) { d.frames.push_back(scan); };
  handlers.on_imu = [&](const ouster::OusterImuSample& s) { d.imu.push_back(s); };
  auto summary = decode_ouster_pcap(capture(stem), d.info, {}, handlers);
  EXPECT_TRUE(summary.ok()) << (summary.ok() ? "" : summary.error().message);
  if (summary.ok()) d.summary = summary.value();
  return d;
}

/// One pixel as the raw packet bytes give it, read with offsets written out here from the manual's tables.
struct RawPixel {
  std::uint32_t range_mm = 0;
  double encoder_ticks = 0;  // LEGACY: the column's encoder field; RNG19: measurement_id · 90112 / W
};

struct RawFrame {
  std::set<std::uint16_t> frame_ids;
  std::map<std::uint16_t, int> measurement_ids;    // id → times seen
  std::map<std::pair<int, int>, RawPixel> pixels;  // (ring, measurement id)
};

RawFrame raw_frame(const std::string& stem, int beams, int columns, bool legacy) {
  RawFrame f;
  for (const auto& r : ballast::test::read_pcap_udp(capture(stem))) {
    if (r.destination_port != 7502) continue;
    const std::uint8_t* p = r.payload.data();
    const std::size_t column_bytes = legacy ? 16 + beams * 12 + 4 : 12 + beams * 12;
    const std::size_t header = legacy ? 0 : 32;
    for (std::size_t c = 0; c < 16; ++c) {
      const std::uint8_t* col = p + header + c * column_bytes;
      const auto m = load_le<std::uint16_t>(col + 8);
      f.frame_ids.insert(legacy ? load_le<std::uint16_t>(col + 10) : load_le<std::uint16_t>(p + 2));
      ++f.measurement_ids[m];
      const double encoder = legacy ? static_cast<double>(load_le<std::uint32_t>(col + 12)) : m * 90112.0 / columns;
      for (int b = 0; b < beams; ++b) {
        const std::uint8_t* ch = col + (legacy ? 16 : 12) + static_cast<std::size_t>(b) * 12;
        const std::uint32_t range = load_le<std::uint32_t>(ch) & (legacy ? 0xFFFFFU : 0x7FFFFU);
        f.pixels[{b, m}] = {range, encoder};
      }
    }
  }
  return f;
}

class RealCapture : public ::testing::TestWithParam<const char*> {};

TEST_P(RealCapture, DecodesToOneCompleteFrameOf1024Columns) {
  const Decoded d = decode(GetParam());
  ASSERT_EQ(d.frames.size(), 1U);
  const LidarScan& scan = d.frames[0];
  EXPECT_EQ(scan.columns, 1024);
  EXPECT_EQ(scan.rings, d.info.beams);
  EXPECT_TRUE(scan.complete());
  EXPECT_EQ(d.summary.frames_complete, 1U);
  EXPECT_EQ(d.summary.frames_incomplete, 0U);
  EXPECT_EQ(d.summary.lidar_datagrams, 64U);
  EXPECT_EQ(d.summary.rejected_lidar_datagrams(), 0U);
  EXPECT_EQ(d.summary.assembler.columns, 1024U);
  EXPECT_TRUE(d.summary.read_error.empty());
  std::uint64_t valid = 0;
  for (const std::uint32_t r : scan.range_mm) valid += r != 0 ? 1U : 0U;
  EXPECT_EQ(d.summary.valid_returns, valid);
  EXPECT_GT(valid, scan.size() / 5) << "a real frame has returns on a good share of its pixels";
}

TEST_P(RealCapture, FrameAndMeasurementIdsAreConsistent) {
  const Decoded d = decode(GetParam());
  ASSERT_EQ(d.frames.size(), 1U);
  const bool legacy = d.info.profile == ouster::LidarProfile::kLegacy;
  const RawFrame raw = raw_frame(GetParam(), d.info.beams, d.info.columns_per_frame, legacy);
  ASSERT_EQ(raw.frame_ids.size(), 1U) << "every packet of the capture carries the same frame id";
  EXPECT_EQ(d.frames[0].frame_id, *raw.frame_ids.begin());
  ASSERT_EQ(raw.measurement_ids.size(), 1024U);
  for (const auto& [m, seen] : raw.measurement_ids) {
    ASSERT_LT(m, 1024) << "measurement id beyond the frame";
    ASSERT_EQ(seen, 1) << "measurement id " << m << " appears " << seen << " times";
    ASSERT_EQ(d.frames[0].column_valid[m], 1) << "column " << m;
  }
}

TEST_P(RealCapture, EveryValidRangeIsInsideTheSensorLimits) {
  const Decoded d = decode(GetParam());
  ASSERT_EQ(d.frames.size(), 1U);
  // Lower bound: no Ouster reports a return closer than its window (≈ 0.25 m; firmware user manual,
  // "Range data"). Upper bound: the range field's full scale (20 bits LEGACY, 19 bits RNG19, in mm) — the
  // data sheets give reach at 10 %/80 % reflectivity, and retro-reflectors return from farther.
  const std::uint32_t full_scale = d.info.profile == ouster::LidarProfile::kLegacy ? 0xFFFFF : 0x7FFFF;
  std::uint32_t lo = full_scale;
  std::uint32_t hi = 0;
  for (const std::uint32_t r : d.frames[0].range_mm) {
    if (r == 0) continue;
    lo = std::min(lo, r);
    hi = std::max(hi, r);
  }
  EXPECT_GE(lo, 250U);
  EXPECT_LT(hi, full_scale);
  RecordProperty("min_range_mm", static_cast<int>(lo));
  RecordProperty("max_range_mm", static_cast<int>(hi));
}

TEST_P(RealCapture, PlyXyzEqualsTheManualsFormulaWithin1mm) {
  const Decoded d = decode(GetParam());
  ASSERT_EQ(d.frames.size(), 1U);
  ballast::test::TempDir dir("wire-ply");
  const auto ply = dir.path() / "frame.ply";
  std::size_t written = 0;
  ASSERT_TRUE(write_frame_ply(d.frames[0], ply, &written).ok());

  // The intrinsics straight from the JSON, not through the driver's metadata parser.
  const auto meta = nlohmann::json::parse(read_bytes(metadata(GetParam())));
  const auto altitude = meta["beam_altitude_angles"].get<std::vector<double>>();
  const auto azimuth = meta["beam_azimuth_angles"].get<std::vector<double>>();
  const auto t = meta["lidar_to_sensor_transform"].get<std::vector<double>>();
  const double n = meta["lidar_origin_to_beam_origin_mm"].get<double>();
  ASSERT_EQ(t.size(), 16U);
  const bool legacy = d.info.profile == ouster::LidarProfile::kLegacy;
  const RawFrame raw = raw_frame(GetParam(), d.info.beams, d.info.columns_per_frame, legacy);

  std::string error;
  const auto vertices = read_ply(ply, &error);
  ASSERT_TRUE(error.empty()) << error;
  ASSERT_EQ(vertices.size(), written);
  std::size_t raw_returns = 0;
  for (const auto& [key, px] : raw.pixels) raw_returns += px.range_mm != 0 ? 1U : 0U;
  EXPECT_EQ(vertices.size(), raw_returns) << "one vertex per return, no-returns left out";

  double worst_mm = 0.0;
  for (const PlyVertex& v : vertices) {
    const auto it = raw.pixels.find({v.ring, v.column});
    ASSERT_NE(it, raw.pixels.end());
    const RawPixel& px = it->second;
    ASSERT_EQ(v.range_mm, px.range_mm);
    // Firmware User Manual, "Lidar Range to XYZ" (DESIGN §4).
    const double r = px.range_mm;
    const double theta_e = 2.0 * std::numbers::pi * (1.0 - px.encoder_ticks / 90112.0);
    const double theta_a = -2.0 * std::numbers::pi * azimuth[v.ring] / 360.0;
    const double phi = 2.0 * std::numbers::pi * altitude[v.ring] / 360.0;
    const double x = (r - n) * std::cos(theta_e + theta_a) * std::cos(phi) + n * std::cos(theta_e);
    const double y = (r - n) * std::sin(theta_e + theta_a) * std::cos(phi) + n * std::sin(theta_e);
    const double z = (r - n) * std::sin(phi);
    const double sx = t[0] * x + t[1] * y + t[2] * z + t[3];
    const double sy = t[4] * x + t[5] * y + t[6] * z + t[7];
    const double sz = t[8] * x + t[9] * y + t[10] * z + t[11];
    const double err_mm =
        std::sqrt(std::pow(static_cast<double>(v.x) * 1e3 - sx, 2) + std::pow(static_cast<double>(v.y) * 1e3 - sy, 2) +
                  std::pow(static_cast<double>(v.z) * 1e3 - sz, 2));
    worst_mm = std::max(worst_mm, err_mm);
    ASSERT_LT(err_mm, 1.0) << "ring " << v.ring << " column " << v.column << " range " << r << " mm";
  }
  RecordProperty("worst_xyz_error_um", static_cast<int>(worst_mm * 1000));
}

INSTANTIATE_TEST_SUITE_P(SharedData, RealCapture, ::testing::Values(kLegacy32, kRng19128), [](const auto& param_info) {
  return std::string(param_info.param).substr(0, 4) == "OS-1" ? "Legacy32" : "Rng19_128";
});

TEST(OusterCaptureImu, Rng19ImuPacketsReadOneG) {
  const Decoded d = decode(kRng19128);
  EXPECT_EQ(d.summary.imu_datagrams, 10U);
  EXPECT_EQ(d.summary.imu_packets, 10U);
  EXPECT_EQ(d.summary.imu_rejected, 0U);
  ASSERT_EQ(d.imu.size(), 10U);
  for (const auto& s : d.imu) {
    // At rest the accelerometer measures 1 g of specific force (sensor frame, +z up on a level mount).
    EXPECT_NEAR(s.accel_sensor_mps2.norm() / ouster::kStandardGravityMps2, 1.0, 0.05);
  }
  EXPECT_NEAR(d.summary.imu_mean_accel_g, 1.0, 0.05);
}

TEST(OusterCaptureImu, LegacyCaptureHasNoImuPackets) {
  const Decoded d = decode(kLegacy32);
  EXPECT_EQ(d.summary.imu_datagrams, 0U);
  EXPECT_EQ(d.summary.other_datagrams, 0U);
}

TEST(OusterPictures, RangeImageIsDestaggeredSoAVerticalEdgeStaysVertical) {
  auto info = ouster::load_metadata(metadata(kLegacy32));
  ASSERT_TRUE(info.ok());
  // A scene with a vertical edge at destaggered column 300: near on the left, far on the right. The sensor
  // reports it staggered (row r shifted left by pixel_shift_by_row[r]); the picture must undo that.
  LidarScan scan;
  scan.reset(info->beams, info->columns_per_frame);
  const int w = info->columns_per_frame;
  for (int ring = 0; ring < info->beams; ++ring) {
    for (int c = 0; c < w; ++c) {
      const int destaggered = (c + info->pixel_shift_by_row[static_cast<std::size_t>(ring)]) % w;
      scan.range_mm[scan.index(static_cast<std::size_t>(ring), static_cast<std::size_t>(c))] =
          destaggered < 300 ? 2000 : 20000;
    }
  }
  const RgbImage image = range_image(scan, *info);
  const int repeat = rows_per_beam(*info);
  EXPECT_EQ(repeat, 3) << "OS1-32 (this unit): 28.1° over 31 gaps = 0.91° between beams, 0.35° between columns";
  ASSERT_EQ(image.width, w);
  ASSERT_EQ(image.height, info->beams * repeat);
  auto pixel = [&](int row, int col) {
    const std::size_t i =
        (static_cast<std::size_t>(row) * static_cast<std::size_t>(w) + static_cast<std::size_t>(col)) * 3;
    return std::array<std::uint8_t, 3>{image.rgb[i], image.rgb[i + 1], image.rgb[i + 2]};
  };
  for (int row = 0; row < image.height; ++row) {
    EXPECT_EQ(pixel(row, 299), pixel(0, 299)) << "row " << row;
    EXPECT_EQ(pixel(row, 300), pixel(0, 300)) << "row " << row;
  }
  EXPECT_NE(pixel(0, 299), pixel(0, 300)) << "near and far get different colours";
}

TEST(OusterPictures, NoReturnIsBlackAndRowsPerBeamIsOneFor128Beams) {
  auto info = ouster::load_metadata(metadata(kRng19128));
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(rows_per_beam(*info), 1);
  LidarScan scan;
  scan.reset(info->beams, info->columns_per_frame);
  scan.range_mm[5] = 1000;  // one return; everything else has none
  const RgbImage image = range_image(scan, *info);
  std::size_t black = 0;
  for (std::size_t i = 0; i < image.rgb.size(); i += 3)
    black += image.rgb[i] + image.rgb[i + 1] + image.rgb[i + 2] == 0;
  EXPECT_EQ(black, scan.size() - 1);
}

}  // namespace
}  // namespace ballast::wire

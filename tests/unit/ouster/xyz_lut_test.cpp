#include "drivers/ouster/xyz_lut.hpp"

#include <gtest/gtest.h>

#include "support/paths.hpp"

namespace ballast::drivers::ouster {
namespace {

// A 16-beam, 16-column sensor with chosen intrinsics, so expected points can be worked out by hand.
SensorInfo tiny_sensor(double altitude_deg, double azimuth_deg, double n_mm) {
  SensorInfo info;
  info.beams = 16;
  info.columns_per_frame = 16;
  info.column_window_last = 15;
  info.beam_altitude_deg.assign(16, altitude_deg);
  info.beam_azimuth_deg.assign(16, azimuth_deg);
  info.pixel_shift_by_row.assign(16, 0);
  info.lidar_origin_to_beam_origin_mm = n_mm;
  return info;
}

void expect_point(const Eigen::Vector3f& p, double x, double y, double z) {
  EXPECT_NEAR(p.x(), x, 1e-5);
  EXPECT_NEAR(p.y(), y, 1e-5);
  EXPECT_NEAR(p.z(), z, 1e-5);
}

TEST(XyzLut, FirstColumnOfLevelBeamPointsAlongX) {
  // m = 0: θe = 2π, so the beam looks along +x; 2 m of range is (2, 0, 0) m.
  const XyzLut lut(tiny_sensor(0, 0, 0));
  expect_point(lut.point(0, 0, 2000), 2.0, 0.0, 0.0);
}

TEST(XyzLut, QuarterTurnColumnLooksAlongMinusY) {
  // m = W/4: θe = 2π·(3/4) → direction (0, −1, 0): the sensor spins clockwise seen from above.
  const XyzLut lut(tiny_sensor(0, 0, 0));
  expect_point(lut.point(5, 4, 1000), 0.0, -1.0, 0.0);
}

TEST(XyzLut, AltitudeTiltsTheBeamUp) {
  // φ = 30°: x = r cos 30°, z = r sin 30°.
  const XyzLut lut(tiny_sensor(30, 0, 0));
  expect_point(lut.point(0, 0, 1000), 0.8660254, 0.0, 0.5);
}

TEST(XyzLut, BeamOriginOffsetAndAzimuthFollowTheManual) {
  // m = 0, azimuth 90° (θa = −π/2), n = 10 mm, r = 1000 mm:
  //   x = (r−n)cos(−π/2) + n = 10 mm,  y = (r−n)sin(−π/2) = −990 mm,  z = 0.
  const XyzLut lut(tiny_sensor(0, 90, 10));
  expect_point(lut.point(0, 0, 1000), 0.010, -0.990, 0.0);
}

TEST(XyzLut, AppliesLidarToSensorTransform) {
  // The OS0's transform: rotate π about z and lift 36.18 mm.
  SensorInfo info = tiny_sensor(0, 0, 0);
  info.lidar_to_sensor = {-1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1, 36.18, 0, 0, 0, 1};
  const XyzLut lut(info);
  expect_point(lut.point(0, 0, 2000), -2.0, 0.0, 0.03618);
}

TEST(XyzLut, EveryPointOfTheTrialUnitLiesAtItsRangeFromTheBeamOrigin) {
  // For the real OS0-64 intrinsics: |p_lidar − n·b| = r − n for every pixel (the beam starts n mm
  // out on the rotating arm), whatever the angles. Checked through the sensor transform.
  auto info = load_metadata(test::shared_data_dir() / "ouster" / "rmf_os0_64.json");
  ASSERT_TRUE(info.ok());
  const XyzLut lut(*info);
  const double n_m = info->lidar_origin_to_beam_origin_mm * 1e-3;
  const Eigen::Vector3d t(0, 0, 0.03618);
  double worst = 0;
  for (std::size_t ring = 0; ring < 64; ++ring) {
    for (std::size_t m = 0; m < 512; m += 7) {
      const double theta_e = 2.0 * 3.14159265358979323846 * (1.0 - static_cast<double>(m) / 512.0);
      const Eigen::Vector3d p_lidar_m =
          Eigen::Vector3d(-1, -1, 1).cwiseProduct(lut.point(ring, m, 5000).cast<double>() - t);
      const Eigen::Vector3d b(std::cos(theta_e), std::sin(theta_e), 0.0);
      worst = std::max(worst, std::abs((p_lidar_m - n_m * b).norm() - (5.0 - n_m)));
    }
  }
  EXPECT_LT(worst, 1e-5);
}

TEST(Destagger, ShiftsEachRowRightByItsShiftWithWrapAround) {
  // 2 rings × 4 columns; ring 0 shift 1, ring 1 shift −1.
  const int staggered[8] = {0, 1, 2, 3, 10, 11, 12, 13};
  int out[8] = {};
  destagger(staggered, out, 2, 4, {1, -1});
  const int expected[8] = {3, 0, 1, 2, 11, 12, 13, 10};
  for (int i = 0; i < 8; ++i) EXPECT_EQ(out[i], expected[i]) << "index " << i;
}

}  // namespace
}  // namespace ballast::drivers::ouster

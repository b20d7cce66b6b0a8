// The per-pixel ray table against the real OS0-64 metadata and the Ouster XYZ formula (DESIGN §4).
#include "mission/manhole/lidar_rays.hpp"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "tank_scene.hpp"

namespace ballast::mission {
namespace {

TEST(LidarRayTable, DestaggerShiftsMatchTheSensorsPixelShiftByRow) {
  const auto model = test::OusterModel::load_rmf_os0_64();
  ASSERT_EQ(model.columns_per_frame, 512);
  const LidarRayTable table = model.ray_table(512);
  ASSERT_EQ(table.rings(), 64);
  ASSERT_EQ(model.pixel_shift_by_row.size(), 64U);
  for (std::size_t r = 0; r < 64; ++r) EXPECT_EQ(table.pixel_shift(r), model.pixel_shift_by_row[r]) << "ring " << r;
  EXPECT_EQ(table.destaggered_column(0, 511), 15);  // 511 + 16 wraps
  EXPECT_EQ(table.destaggered_column(1, 2), 509);   // 2 − 5 wraps
}

TEST(LidarRayTable, EveryReturnLiesOnItsPixelsRay) {
  // Points of a rendered scan (the Ouster formula, in the test) lie on the table's rays at distance r − n.
  const auto model = test::OusterModel::load_rmf_os0_64();
  const LidarRayTable table = model.ray_table(1024);
  test::TankScene scene;
  scene.holes.push_back({0.0, 0.9, 0.6, 0.8, 0.15});
  LidarScan scan;
  test::RenderOptions options;
  options.columns = 1024;
  options.range_noise_sigma_m = 0.0;
  test::render_scan(scene, model, test::sensor_pose_facing_wall(scene, 1.5, 0.0, 1.2, 20.0), options, scan);
  double worst_m = 0.0;
  std::size_t checked = 0;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    if (scan.range_mm[i] == 0) continue;
    const double t = scan.range_mm[i] * 1e-3 - model.lidar_origin_to_beam_origin_mm * 1e-3;
    const Eigen::Vector3d on_ray = table.origin_sensor(i).cast<double>() + t * table.direction_sensor(i).cast<double>();
    worst_m = std::max(worst_m, (on_ray - scan.points_sensor[i].cast<double>()).norm());
    ++checked;
  }
  EXPECT_GT(checked, scan.size() / 2);
  EXPECT_LT(worst_m, 1e-4);
  // The top beam points up by its altitude angle.
  EXPECT_NEAR(std::asin(static_cast<double>(table.direction_sensor(0).z())) * 180.0 / 3.14159265358979, 45.85, 1e-3);
}

TEST(LidarRayTable, RejectsInconsistentIntrinsicsWithAMessage) {
  const auto model = test::OusterModel::load_rmf_os0_64();
  OusterBeamIntrinsics bad = model.intrinsics(512);
  bad.beam_azimuth_deg.pop_back();
  auto result = LidarRayTable::from_ouster(bad);
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.error().message.find("beam_azimuth_angles"), std::string::npos);

  bad = model.intrinsics(0);
  result = LidarRayTable::from_ouster(bad);
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.error().message.find("columns_per_frame"), std::string::npos);

  bad = model.intrinsics(512);
  bad.beam_altitude_deg[3] = std::numeric_limits<double>::quiet_NaN();
  result = LidarRayTable::from_ouster(bad);
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.error().message.find("beam_altitude_angles[3]"), std::string::npos);

  bad = model.intrinsics(512);
  bad.lidar_to_sensor(0, 0) = 2.0;
  result = LidarRayTable::from_ouster(bad);
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.error().message.find("lidar_to_sensor_transform"), std::string::npos);

  bad = model.intrinsics(512);
  bad.beam_altitude_deg.clear();
  bad.beam_azimuth_deg.clear();
  EXPECT_FALSE(LidarRayTable::from_ouster(bad).ok());
}

}  // namespace
}  // namespace ballast::mission

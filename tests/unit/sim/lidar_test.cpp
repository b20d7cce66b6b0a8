#include "sim/lidar.hpp"

#include <cmath>
#include <numbers>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "sim/geometry.hpp"
#include "sim/ray_scene.hpp"
#include "sim_test_support.hpp"

namespace ballast::sim {
namespace {

using ::testing::HasSubstr;

// Where a ray from `o` along unit `d` leaves the box interior [0,4]×[0,3]×[0,3] (the empty box).
double exit_distance(const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  const Eigen::Vector3d lo(0, 0, 0);
  const Eigen::Vector3d hi(4, 3, 3);
  double t = 1e9;
  for (int k = 0; k < 3; ++k) {
    if (d[k] > 1e-12) t = std::min(t, (hi[k] - o[k]) / d[k]);
    if (d[k] < -1e-12) t = std::min(t, (lo[k] - o[k]) / d[k]);
  }
  return t;
}

struct EmptyBox {
  explicit EmptyBox(const std::string& lidar_extra = "")
      : scenario(test::parse_or_die(test::empty_box_yaml("", lidar_extra))) {
    auto g = build_world(scenario);
    EXPECT_TRUE(g.ok());
    geometry = std::move(g).value();
    auto r = RayScene::create(geometry);
    EXPECT_TRUE(r.ok());
    scene = std::move(r).value();
    auto in = LidarIntrinsics::load(scenario.lidar.metadata);
    EXPECT_TRUE(in.ok());
    intrinsics = std::move(in).value();
  }
  /// One full scan with the body at `body` (every column at the same pose).
  LidarScan scan(LidarModel& lidar, const Pose& body) {
    LidarScan out;
    lidar.prepare(out);
    const Pose world_sensor = body.compose(lidar.body_to_sensor());
    for (std::size_t c = 0; c < lidar.columns(); ++c) {
      lidar.cast_column(*scene, geometry, world_sensor, c, lidar.column_offset_ns(c), out);
    }
    return out;
  }
  Scenario scenario;
  WorldGeometry geometry;
  std::unique_ptr<RayScene> scene;
  LidarIntrinsics intrinsics;
};

TEST(Lidar, EmptyBoxReturnsTheAnalyticRangesAndTheDriverFormulaPoints) {
  EmptyBox box;
  LidarModel lidar(box.scenario.lidar, box.intrinsics, 1);
  ASSERT_EQ(lidar.rings(), 64);
  ASSERT_EQ(lidar.columns(), 1024);
  const Pose body = Pose::from_position_yaw({2.0, 1.4, 1.3}, 0.3);
  const LidarScan scan = box.scan(lidar, body);
  const Pose world_sensor = body.compose(lidar.body_to_sensor());
  // The DESIGN §4 formula, written out here independently of the model.
  const double n_mm = box.intrinsics.origin_to_beam_origin_mm;
  const Eigen::Matrix4d l2s = box.intrinsics.lidar_to_sensor;
  std::size_t checked = 0;
  for (std::size_t c = 0; c < scan.columns; ++c) {
    const double enc = static_cast<double>(c) * 90112.0 / scan.columns;
    const double theta_e = 2 * std::numbers::pi * (1 - enc / 90112.0);
    for (std::size_t r = 0; r < scan.rings; ++r) {
      const double theta_a = -2 * std::numbers::pi * box.intrinsics.azimuth_deg[r] / 360.0;
      const double phi = 2 * std::numbers::pi * box.intrinsics.altitude_deg[r] / 360.0;
      auto point_mm = [&](double range_mm) {
        const Eigen::Vector4d p(
            (range_mm - n_mm) * std::cos(theta_e + theta_a) * std::cos(phi) + n_mm * std::cos(theta_e),
            (range_mm - n_mm) * std::sin(theta_e + theta_a) * std::cos(phi) + n_mm * std::sin(theta_e),
            (range_mm - n_mm) * std::sin(phi), 1.0);
        return Eigen::Vector3d((l2s * p).head<3>());
      };
      // The ray: from the beam origin (range = n) towards a far point of the same beam.
      const Eigen::Vector3d o_w = world_sensor.transform(point_mm(n_mm) * 1e-3);
      const Eigen::Vector3d d_w = (world_sensor.transform(point_mm(n_mm + 1000.0) * 1e-3) - o_w).normalized();
      const double expected_mm = (exit_distance(o_w, d_w) * 1e3) + n_mm;
      const std::size_t i = scan.index(r, c);
      ASSERT_NE(scan.range_mm[i], 0U) << "ring " << r << " column " << c;
      ASSERT_NEAR(static_cast<double>(scan.range_mm[i]), expected_mm, 1.5) << "ring " << r << " column " << c;
      const Eigen::Vector3d p = point_mm(scan.range_mm[i]) * 1e-3;
      ASSERT_LT((scan.points_sensor[i].cast<double>() - p).norm(), 1e-4);
      ++checked;
    }
    EXPECT_EQ(scan.column_valid[c], 1);
    EXPECT_EQ(scan.column_stamp_ns[c], lidar.column_offset_ns(c));
  }
  EXPECT_EQ(checked, 64U * 1024U);
  EXPECT_TRUE(scan.complete());
  EXPECT_EQ(scan.column_stamp_ns[512], 50'000'000);  // half of a 10 Hz sweep
}

TEST(Lidar, NoReturnBeyondMaxRange) {
  EmptyBox box(", max_range_m: 1.6");
  LidarModel lidar(box.scenario.lidar, box.intrinsics, 1);
  const LidarScan scan = box.scan(lidar, Pose::from_position_yaw({2.0, 1.5, 1.5}, 0.0));
  std::size_t empty = 0;
  std::size_t valid = 0;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    if (scan.range_mm[i] == 0) {
      ++empty;
      EXPECT_TRUE(std::isnan(scan.points_sensor[i].x()));
    } else {
      ++valid;
      EXPECT_LE(scan.range_mm[i], 1600U);
    }
  }
  // From the centre of a 4 × 3 × 3 m box the side walls (1.5 m) are in range, the end walls (2 m) not.
  EXPECT_GT(empty, scan.size() / 10);
  EXPECT_GT(valid, scan.size() / 20);
}

TEST(Lidar, RangeNoiseHasTheConfiguredSigma) {
  EmptyBox exact;
  EmptyBox noisy(", range_noise_sigma_m: 0.02");
  LidarModel a(exact.scenario.lidar, exact.intrinsics, 1);
  LidarModel b(noisy.scenario.lidar, noisy.intrinsics, 1);
  const Pose body = Pose::from_position_yaw({2.0, 1.5, 1.5}, 0.0);
  const LidarScan sa = exact.scan(a, body);
  const LidarScan sb = noisy.scan(b, body);
  double sum = 0;
  double sum2 = 0;
  for (std::size_t i = 0; i < sa.size(); ++i) {
    const double e = (static_cast<double>(sb.range_mm[i]) - static_cast<double>(sa.range_mm[i])) * 1e-3;
    sum += e;
    sum2 += e * e;
  }
  const double n = static_cast<double>(sa.size());
  const double mean = sum / n;
  const double sigma = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.001);
  EXPECT_NEAR(sigma, 0.02, 0.001);
}

TEST(Lidar, ReadsEveryShippedMetadataAndNamesABadFile) {
  for (const auto& [file, beams] : {std::pair{"rmf_os0_64.json", 64U}, std::pair{"OS-1-32-G_v2.1.1_1024x10.json", 32U},
                                    std::pair{"OS-2-128-U1_v2.3.0_1024x10.json", 128U}}) {
    auto in = LidarIntrinsics::load(ballast::test::shared_data_dir() / "ouster" / file);
    ASSERT_TRUE(in.ok()) << in.error().message;
    EXPECT_EQ(in->rings(), beams) << file;
    EXPECT_GT(in->altitude_deg.front(), in->altitude_deg.back()) << "ring 0 is the top beam";
  }
  ballast::test::TempDir dir("sim-lidar");
  const auto bad = dir.write("bad.json", "{\"beam_altitude_angles\": [1, 2], \"beam_azimuth_angles\": [0]}");
  auto in = LidarIntrinsics::load(bad);
  ASSERT_FALSE(in.ok());
  EXPECT_THAT(in.error().message, HasSubstr(bad.string()));
  EXPECT_THAT(in.error().message, HasSubstr("differ in length"));
  const auto junk = dir.write("junk.json", "{not json");
  EXPECT_THAT(LidarIntrinsics::load(junk).error().message, HasSubstr("not valid JSON"));
}

}  // namespace
}  // namespace ballast::sim

// The manhole detector on synthetic OS0-64 scans of a wall between two compartments (issue 8).
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "mission/manhole/manhole_detector.hpp"
#include "support/alloc_counter.hpp"
#include "tank_scene.hpp"

namespace ballast::mission {
namespace {

using test::RenderOptions;
using test::RoundedHole;
using test::TankScene;

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / std::numbers::pi;
}

class DetectorTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { model_ = new test::OusterModel(test::OusterModel::load_rmf_os0_64()); }
  static void TearDownTestSuite() {
    delete model_;
    model_ = nullptr;
  }

  static TankScene scene_with(std::vector<RoundedHole> holes, bool stiffeners = true) {
    TankScene scene;
    scene.world_from_wall = Pose::from_position_yaw(Eigen::Vector3d(12.0, -3.0, 0.0), 0.0);
    scene.holes = std::move(holes);
    if (stiffeners) scene.add_stiffeners(0.2, 0.7, 0.2, 0.2);
    return scene;
  }

  const DetectionReport& detect(ManholeDetector& detector, const TankScene& scene, const Pose& sensor,
                                const RenderOptions& options = {}) {
    test::render_scan(scene, *model_, sensor, options, scan_);
    return detector.detect(scan_, sensor, scene.hint());
  }

  static test::OusterModel* model_;
  LidarScan scan_;
};

test::OusterModel* DetectorTest::model_ = nullptr;

struct ManholeSize {
  double width_m;
  double height_m;
  double sill_m;
  double corner_radius_m;
};

TEST_F(DetectorTest, LocatesTheThreeManholeSizesFromManyPoses) {
  const ManholeSize sizes[] = {{0.6, 0.8, 0.5, 0.15}, {0.5, 0.7, 0.4, 0.12}, {0.6, 1.3, 0.3, 0.2}};
  ManholeDetector detector(model_->ray_table(512), ManholeDetectorParams{});
  double worst_centre_m = 0.0, worst_normal_deg = 0.0, worst_size_m = 0.0;
  for (const auto& size : sizes) {
    const RoundedHole hole{0.1, size.sill_m + 0.5 * size.height_m, size.width_m, size.height_m, size.corner_radius_m};
    const TankScene scene = scene_with({hole});
    for (const double distance : {1.0, 2.0, 3.0}) {
      for (const double bearing_deg : {-30.0, 0.0, 30.0}) {
        for (const double yaw_deg : {0.0, 35.0, -110.0}) {
          const double lateral = hole.centre_y_m - distance * std::tan(bearing_deg * std::numbers::pi / 180.0);
          const Pose sensor = test::sensor_pose_facing_wall(scene, distance, lateral, 1.2, yaw_deg);
          const DetectionReport& report = detect(detector, scene, sensor);
          SCOPED_TRACE(::testing::Message() << size.width_m << "x" << size.height_m << " d=" << distance
                                            << " bearing=" << bearing_deg << " yaw=" << yaw_deg);
          ASSERT_EQ(report.status, DetectionStatus::kOk);
          ASSERT_EQ(report.candidates.size(), 1U)
              << "small " << report.rejected_small << " open " << report.rejected_not_closed << " size "
              << report.rejected_size << " blocked " << report.rejected_blocked;
          const OpeningCandidate& c = report.candidates[0];
          const double centre_error = (c.centre_enu - scene.hole_centre_world(0)).norm();
          const double normal_error = angle_deg(c.normal_enu, scene.normal_world());
          EXPECT_LE(centre_error, 0.05);
          EXPECT_LE(normal_error, 3.0);
          EXPECT_NEAR(c.width_m, size.width_m, 0.07);
          EXPECT_NEAR(c.height_m, size.height_m, 0.09);
          worst_centre_m = std::max(worst_centre_m, centre_error);
          worst_normal_deg = std::max(worst_normal_deg, normal_error);
          worst_size_m =
              std::max({worst_size_m, std::abs(c.width_m - size.width_m), std::abs(c.height_m - size.height_m)});
        }
      }
    }
  }
  std::printf("worst centre error %.3f m, normal %.2f deg, size %.3f m\n", worst_centre_m, worst_normal_deg,
              worst_size_m);
}

}  // namespace
}  // namespace ballast::mission

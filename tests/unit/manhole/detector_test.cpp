// The manhole detector on synthetic OS0-64 scans of a wall between two compartments (issue 8).
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numbers>
#include <tuple>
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

TEST_F(DetectorTest, MeasuresAnObroundManholeWithSemicircularEnds) {
  // 0.6 × 0.8 m with 0.3 m corner radius: straight sides only 0.2 m long, top and bottom fully round.
  const TankScene scene = scene_with({RoundedHole{0.0, 0.9, 0.6, 0.8, 0.3}});
  ManholeDetector detector(model_->ray_table(512), ManholeDetectorParams{});
  double worst_centre_m = 0.0, worst_width_m = 0.0, worst_height_m = 0.0;
  for (const double distance : {1.0, 2.0, 3.0}) {
    for (const double lateral : {-1.0, 0.0, 1.0}) {
      const DetectionReport& report =
          detect(detector, scene, test::sensor_pose_facing_wall(scene, distance, lateral, 1.2, 0.0));
      ASSERT_EQ(report.candidates.size(), 1U) << "d=" << distance << " y=" << lateral;
      const OpeningCandidate& c = report.candidates[0];
      worst_centre_m = std::max(worst_centre_m, (c.centre_enu - scene.hole_centre_world(0)).norm());
      worst_width_m = std::max(worst_width_m, std::abs(c.width_m - 0.6));
      worst_height_m = std::max(worst_height_m, std::abs(c.height_m - 0.8));
    }
  }
  EXPECT_LE(worst_centre_m, 0.05);
  EXPECT_LE(worst_width_m, 0.07);
  EXPECT_LE(worst_height_m, 0.09);
  std::printf("obround: worst centre error %.3f m, width %.3f m, height %.3f m\n", worst_centre_m, worst_width_m,
              worst_height_m);
}

TEST_F(DetectorTest, RejectsALargeOpeningOutsideTheSizeWindow) {
  // A 2 m wide large opening (DESIGN §1: compartments "joined by large openings or by manholes").
  const TankScene scene = scene_with({RoundedHole{0.0, 1.15, 2.0, 1.5, 0.1}}, /*stiffeners=*/false);
  const Pose sensor = test::sensor_pose_facing_wall(scene, 2.5, 0.3, 1.2, 10.0);
  ManholeDetector detector(model_->ray_table(512), ManholeDetectorParams{});
  const DetectionReport& report = detect(detector, scene, sensor);
  ASSERT_EQ(report.status, DetectionStatus::kOk);
  EXPECT_TRUE(report.candidates.empty());
  EXPECT_EQ(report.rejected_size, 1U);

  // The size window is what rejects it: widened, the same opening is measured correctly.
  ManholeDetectorParams wide;
  wide.max_width_m = 2.5;
  ManholeDetector wide_detector(model_->ray_table(512), wide);
  const DetectionReport& wide_report = detect(wide_detector, scene, sensor);
  ASSERT_EQ(wide_report.candidates.size(), 1U);
  EXPECT_NEAR(wide_report.candidates[0].width_m, 2.0, 0.07);
  EXPECT_NEAR(wide_report.candidates[0].height_m, 1.5, 0.09);
}

TEST_F(DetectorTest, RejectsAnOpeningTooSmallForTheWindow) {
  const TankScene scene = scene_with({RoundedHole{0.0, 0.8, 0.3, 0.35, 0.08}}, /*stiffeners=*/false);
  const Pose sensor = test::sensor_pose_facing_wall(scene, 1.5, 0.0, 1.0, 0.0);
  ManholeDetector detector(model_->ray_table(512), ManholeDetectorParams{});
  const DetectionReport& report = detect(detector, scene, sensor);
  ASSERT_EQ(report.status, DetectionStatus::kOk);
  EXPECT_TRUE(report.candidates.empty());
  EXPECT_EQ(report.rejected_size, 1U);
}

TankScene cluttered_scene(std::vector<RoundedHole> holes) {
  TankScene scene;
  scene.world_from_wall = Pose::from_position_yaw(Eigen::Vector3d(-4.0, 7.5, 0.0), 0.0);
  scene.holes = std::move(holes);
  // Drain holes and scallops near the floor: real holes through the plate, too small to be manholes.
  for (const double y : {-1.6, -0.9, 1.0, 1.7}) scene.holes.push_back(RoundedHole{y, 0.08, 0.12, 0.08, 0.03});
  scene.add_stiffeners(0.2, 0.7, 0.25, 0.2);
  // An anode on the wall, a bracket, and a pipe running in front of the wall.
  scene.solids.push_back({Eigen::Vector3d(-0.12, 1.2, 1.3), Eigen::Vector3d(-0.02, 1.3, 1.7)});
  scene.solids.push_back({Eigen::Vector3d(-0.4, -1.5, 2.0), Eigen::Vector3d(0.0, -1.3, 2.45)});
  scene.solids.push_back({Eigen::Vector3d(-0.7, -2.1, 2.55), Eigen::Vector3d(-0.6, 2.1, 2.65)});
  return scene;
}

TEST_F(DetectorTest, IgnoresStiffenersPipesAndDrainHoles) {
  const TankScene scene = cluttered_scene({RoundedHole{-0.2, 0.9, 0.6, 0.8, 0.15}});
  ManholeDetector detector(model_->ray_table(512), ManholeDetectorParams{});
  for (const auto& [distance, lateral, yaw] : {std::tuple{1.2, 0.5, 0.0}, {2.0, -1.2, 60.0}, {3.0, 1.0, -20.0}}) {
    SCOPED_TRACE(::testing::Message() << "d=" << distance << " y=" << lateral);
    const DetectionReport& report =
        detect(detector, scene, test::sensor_pose_facing_wall(scene, distance, lateral, 1.3, yaw));
    ASSERT_EQ(report.status, DetectionStatus::kOk);
    ASSERT_EQ(report.candidates.size(), 1U);
    EXPECT_LE((report.candidates[0].centre_enu - scene.hole_centre_world(0)).norm(), 0.05);
    EXPECT_GT(report.components, 1U) << "the drain holes were seen and rejected, not missed";
  }
}

TEST_F(DetectorTest, ReportsNothingOnAClutteredWallWithoutManhole) {
  const TankScene scene = cluttered_scene({});
  ManholeDetector detector(model_->ray_table(512), ManholeDetectorParams{});
  for (const double distance : {1.0, 2.0, 3.0}) {
    for (const double lateral : {-1.0, 0.0, 1.2}) {
      const DetectionReport& report =
          detect(detector, scene, test::sensor_pose_facing_wall(scene, distance, lateral, 1.4, 15.0));
      ASSERT_EQ(report.status, DetectionStatus::kOk);
      EXPECT_TRUE(report.candidates.empty()) << "d=" << distance << " y=" << lateral;
    }
  }
}

TEST_F(DetectorTest, DoesNotReportABlockedManhole) {
  const RoundedHole hole{0.0, 0.9, 0.6, 0.8, 0.15};
  ManholeDetector detector(model_->ray_table(512), ManholeDetectorParams{});
  const TankScene open = scene_with({hole});
  const Pose sensor = test::sensor_pose_facing_wall(open, 1.75, 0.2, 1.0, 0.0);
  ASSERT_EQ(detect(detector, open, sensor).candidates.size(), 1U) << "control: the open manhole is found";

  for (const double gap_m : {0.02, 0.15, 0.4}) {  // a cover plate right behind the opening, or further back
    TankScene blocked = open;
    blocked.block_hole_behind(0, gap_m, 0.1);
    EXPECT_TRUE(detect(detector, blocked, sensor).candidates.empty()) << "plate " << gap_m << " m behind";
  }
  TankScene filled = open;  // a plate in the opening itself, flush with the wall
  filled.solids.push_back({Eigen::Vector3d(0.0, -0.3, 0.5), Eigen::Vector3d(0.012, 0.3, 1.3)});
  EXPECT_TRUE(detect(detector, filled, sensor).candidates.empty());

  TankScene obstructed = open;  // a pipe across the passage just behind the wall
  obstructed.solids.push_back({Eigen::Vector3d(0.25, -1.0, 0.85), Eigen::Vector3d(0.35, 1.0, 0.95)});
  const DetectionReport& report = detect(detector, obstructed, sensor);
  EXPECT_TRUE(report.candidates.empty());
  EXPECT_EQ(report.rejected_blocked, 1U);
}

TEST_F(DetectorTest, CountsRaysWithoutReturnThroughTheOpeningAsOpen) {
  TankScene scene = scene_with({RoundedHole{0.3, 1.0, 0.6, 0.8, 0.15}});
  scene.next_returns = false;
  ManholeDetector detector(model_->ray_table(512), ManholeDetectorParams{});
  const Pose sensor = test::sensor_pose_facing_wall(scene, 2.0, -0.4, 1.2, 30.0);
  const DetectionReport& report = detect(detector, scene, sensor);
  std::size_t no_returns = 0;
  for (const auto r : scan_.range_mm) no_returns += r == 0 ? 1 : 0;
  ASSERT_GT(no_returns, 20U) << "the scene really produces rays without return";
  ASSERT_EQ(report.candidates.size(), 1U);
  EXPECT_LE((report.candidates[0].centre_enu - scene.hole_centre_world(0)).norm(), 0.05);
}

TEST_F(DetectorTest, WorksOnWallsFacingEveryAxisAndATiltedSensor) {
  for (const double wall_yaw_deg : {0.0, 90.0, 180.0, -90.0}) {
    TankScene scene = scene_with({RoundedHole{-0.4, 0.95, 0.5, 0.7, 0.12}});
    scene.world_from_wall =
        Pose::from_position_yaw(Eigen::Vector3d(3.0, -2.0, 0.5), wall_yaw_deg * std::numbers::pi / 180.0);
    ManholeDetector detector(model_->ray_table(512), ManholeDetectorParams{});
    const Pose sensor = test::sensor_pose_facing_wall(scene, 2.2, 0.3, 1.1, -20.0, /*pitch=*/6.0, /*roll=*/-4.0);
    const DetectionReport& report = detect(detector, scene, sensor);
    SCOPED_TRACE(::testing::Message() << "wall yaw " << wall_yaw_deg);
    ASSERT_EQ(report.candidates.size(), 1U);
    EXPECT_LE((report.candidates[0].centre_enu - scene.hole_centre_world(0)).norm(), 0.05);
    EXPECT_LE(angle_deg(report.candidates[0].normal_enu, scene.normal_world()), 3.0);
  }
}

TEST_F(DetectorTest, ToleratesBlueprintPriorsOffBy30cmAnd10Percent) {
  const TankScene scene = scene_with({RoundedHole{0.2, 0.9, 0.6, 0.8, 0.15}});
  ManholeDetector detector(model_->ray_table(512), ManholeDetectorParams{});
  const Pose sensor = test::sensor_pose_facing_wall(scene, 1.75, 0.0, 1.1, 0.0);
  test::render_scan(scene, *model_, sensor, {}, scan_);
  for (const double sx : {-1.0, 1.0}) {
    for (const double sy : {-1.0, 1.0}) {
      WallHint hint = scene.hint();
      hint.current.centre_enu += Eigen::Vector3d(0.3 * sx, 0.3 * sy, 0.1);
      hint.next.centre_enu += Eigen::Vector3d(-0.3 * sx, 0.2 * sy, -0.1);
      hint.current.size_m *= 1.0 + 0.1 * sx;
      hint.next.size_m *= 1.0 - 0.1 * sy;
      const DetectionReport& report = detector.detect(scan_, sensor, hint);
      ASSERT_EQ(report.candidates.size(), 1U) << sx << " " << sy;
      EXPECT_LE((report.candidates[0].centre_enu - scene.hole_centre_world(0)).norm(), 0.05);
    }
  }
}

TEST_F(DetectorTest, WorksWith1024Columns) {
  const TankScene scene = scene_with({RoundedHole{0.0, 0.85, 0.5, 0.7, 0.12}});
  ManholeDetector detector(model_->ray_table(1024), ManholeDetectorParams{});
  RenderOptions options;
  options.columns = 1024;
  const DetectionReport& report =
      detect(detector, scene, test::sensor_pose_facing_wall(scene, 3.0, 1.2, 1.4, 80.0), options);
  ASSERT_EQ(report.candidates.size(), 1U);
  EXPECT_LE((report.candidates[0].centre_enu - scene.hole_centre_world(0)).norm(), 0.05);
  EXPECT_NEAR(report.candidates[0].width_m, 0.5, 0.05);
}

TEST_F(DetectorTest, SameScanAndSeedGiveTheSameBytes) {
  const TankScene scene = cluttered_scene({RoundedHole{0.0, 0.9, 0.6, 0.8, 0.15}});
  const Pose sensor = test::sensor_pose_facing_wall(scene, 2.0, 0.5, 1.2, 5.0);
  test::render_scan(scene, *model_, sensor, {}, scan_);
  ManholeDetector first(model_->ray_table(512), ManholeDetectorParams{});
  ManholeDetector second(model_->ray_table(512), ManholeDetectorParams{});
  const OpeningCandidate a = first.detect(scan_, sensor, scene.hint()).candidates[0];
  (void)second.detect(scan_, test::sensor_pose_facing_wall(scene, 1.0, 0.0, 1.0, 0.0), scene.hint());  // other history
  const DetectionReport& report = second.detect(scan_, sensor, scene.hint());
  ASSERT_EQ(report.candidates.size(), 1U);
  const OpeningCandidate& b = report.candidates[0];
  EXPECT_EQ(std::memcmp(a.centre_enu.data(), b.centre_enu.data(), sizeof(double) * 3), 0);
  EXPECT_EQ(std::memcmp(a.normal_enu.data(), b.normal_enu.data(), sizeof(double) * 3), 0);
  EXPECT_EQ(std::memcmp(&a.width_m, &b.width_m, sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(&a.height_m, &b.height_m, sizeof(double)), 0);
  EXPECT_EQ(a.plane_inliers, b.plane_inliers);
}

TEST_F(DetectorTest, DoesNotAllocatePerScan) {
  const TankScene scene =
      cluttered_scene({RoundedHole{0.0, 0.9, 0.6, 0.8, 0.15}, RoundedHole{1.3, 1.0, 0.5, 0.7, 0.12}});
  std::vector<LidarScan> scans(4);
  std::vector<Pose> poses;
  for (std::size_t i = 0; i < scans.size(); ++i) {
    poses.push_back(test::sensor_pose_facing_wall(scene, 1.5 + 0.4 * static_cast<double>(i),
                                                  0.2 * static_cast<double>(i), 1.2, 10.0 * static_cast<double>(i)));
    test::render_scan(scene, *model_, poses.back(), {}, scans[i]);
  }
  const WallHint hint = scene.hint();
  ManholeDetector detector(model_->ray_table(512), ManholeDetectorParams{});
  std::size_t found = 0;
  test::AllocationWindow window;
  for (int round = 0; round < 3; ++round) {
    for (std::size_t i = 0; i < scans.size(); ++i) found += detector.detect(scans[i], poses[i], hint).candidates.size();
  }
  EXPECT_EQ(window.allocations(), 0U);
  EXPECT_GE(found, 12U) << "the scans held manholes: the detector did real work";
}

TEST_F(DetectorTest, ReportsBadInputAsAStatusAndCountsIt) {
  ManholeDetector detector(model_->ray_table(512), ManholeDetectorParams{});
  const TankScene scene = scene_with({RoundedHole{0.0, 0.9, 0.6, 0.8, 0.15}});
  const Pose sensor = test::sensor_pose_facing_wall(scene, 2.0, 0.0, 1.2, 0.0);

  LidarScan wrong_shape;
  wrong_shape.reset(32, 512);
  EXPECT_EQ(detector.detect(wrong_shape, sensor, scene.hint()).status, DetectionStatus::kScanShapeMismatch);

  test::render_scan(scene, *model_, sensor, {}, scan_);
  Pose nan_pose = sensor;
  nan_pose.position.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(detector.detect(scan_, nan_pose, scene.hint()).status, DetectionStatus::kBadInput);

  WallHint diagonal = scene.hint();  // the next compartment only touches the current one at a corner
  diagonal.next.centre_enu = diagonal.current.centre_enu + Eigen::Vector3d(4.8, 4.2, 0.0);
  EXPECT_EQ(detector.detect(scan_, sensor, diagonal).status, DetectionStatus::kBadInput);

  WallHint zero_size = scene.hint();
  zero_size.next.size_m.x() = 0.0;
  EXPECT_EQ(detector.detect(scan_, sensor, zero_size).status, DetectionStatus::kBadInput);
  EXPECT_EQ(detector.rejected_scans(), 4U);

  WallHint elsewhere = scene.hint();  // a wall 20 m away: nothing there to fit
  elsewhere.current.centre_enu.y() += 20.0;
  elsewhere.next.centre_enu.y() += 20.0;
  const DetectionReport& report = detector.detect(scan_, sensor, elsewhere);
  EXPECT_EQ(report.status, DetectionStatus::kNoWall);
  EXPECT_TRUE(report.candidates.empty());
  EXPECT_EQ(detector.scans_processed(), 5U);
}

TEST(DetectorParams, DefaultsValidateAndBadValuesNameTheField) {
  EXPECT_TRUE(ManholeDetectorParams{}.validate().ok());
  ManholeDetectorParams p;
  p.max_width_m = 0.3;
  ASSERT_FALSE(p.validate().ok());
  EXPECT_NE(p.validate().error().message.find("max_width_m"), std::string::npos);
  p = {};
  p.empty_depth_m = -1.0;
  EXPECT_NE(p.validate().error().message.find("empty_depth_m"), std::string::npos);
  p = {};
  p.plane_inlier_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(p.validate().error().message.find("plane_inlier_m"), std::string::npos);
  p = {};
  p.max_candidates = 0;
  EXPECT_NE(p.validate().error().message.find("max_candidates"), std::string::npos);
}

}  // namespace
}  // namespace ballast::mission

// Detector → tracker → choice → traversal on synthetic OS0-64 scans: what the mission does at a wall.
#include <cmath>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "mission/manhole/manhole_detector.hpp"
#include "mission/manhole/manhole_tracker.hpp"
#include "mission/manhole/traversal.hpp"
#include "tank_scene.hpp"

namespace ballast::mission {
namespace {

using test::RoundedHole;
using test::TankScene;

constexpr TimeNs kScanNs = 100 * kNsPerMs;  // 10 Hz

class ScanPipelineTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { model_ = new test::OusterModel(test::OusterModel::load_rmf_os0_64()); }
  static void TearDownTestSuite() {
    delete model_;
    model_ = nullptr;
  }
  ScanPipelineTest() : detector_(model_->ray_table(512), ManholeDetectorParams{}), tracker_(ManholeTrackerParams{}) {}

  /// Scans of `scene` from `sensor` (jittered by a few cm and degrees per scan, as a hovering robot).
  const DetectionReport& scan_from(const TankScene& scene, const Pose& sensor, int k) {
    const Eigen::Vector3d jitter(0.02 * std::sin(1.3 * k), 0.03 * std::cos(0.7 * k), 0.02 * std::sin(2.1 * k));
    const Pose jittered{
        sensor.position + jitter,
        sensor.orientation * Eigen::Quaterniond(Eigen::AngleAxisd(0.03 * std::sin(k), Eigen::Vector3d::UnitZ()))};
    test::RenderOptions options;
    options.seed = 100 + static_cast<std::uint64_t>(k);
    test::render_scan(scene, *model_, jittered, options, scan_);
    return detector_.detect(scan_, jittered, scene.hint());
  }

  static TankScene three_manholes() {
    TankScene scene;
    scene.world_from_wall = Pose::from_position_yaw(Eigen::Vector3d(6.0, 2.0, 0.0), std::numbers::pi / 2.0);
    scene.holes = {RoundedHole{-1.3, 0.9, 0.6, 0.8, 0.15},   // fits, 1.3 m from the middle
                   RoundedHole{0.0, 0.8, 0.42, 0.6, 0.12},   // nearest, but too narrow for 0.38 m + 2 × 5 cm
                   RoundedHole{1.0, 0.85, 0.5, 0.7, 0.12}};  // fits, 1.0 m from the middle: the one to take
    scene.add_stiffeners(0.2, 0.7, 0.2, 0.2);
    return scene;
  }

  static test::OusterModel* model_;
  LidarScan scan_;
  ManholeDetector detector_;
  ManholeTracker tracker_;
};

test::OusterModel* ScanPipelineTest::model_ = nullptr;

TEST_F(ScanPipelineTest, ChoosesTheManholeNearestTheNextCompartmentThatTheRobotFitsThrough) {
  const TankScene scene = three_manholes();
  const Pose hover = test::sensor_pose_facing_wall(scene, 2.6, 0.0, 1.3, 0.0);
  for (int k = 0; k < 4; ++k) {
    const DetectionReport& report = scan_from(scene, hover, k);
    ASSERT_EQ(report.status, DetectionStatus::kOk);
    EXPECT_EQ(report.candidates.size(), 3U) << "scan " << k;
    tracker_.update(report);
  }
  ASSERT_EQ(tracker_.tracks().size(), 3U);
  for (const auto& t : tracker_.tracks()) EXPECT_TRUE(t.confirmed);
  const auto chosen = choose_manhole(tracker_.tracks(), scene.next_prior().centre_enu, RobotClearance{});
  ASSERT_TRUE(chosen.has_value());
  const OpeningTrack& track = tracker_.tracks()[*chosen];
  EXPECT_LE((track.estimate.centre_enu - scene.hole_centre_world(2)).norm(), 0.05);
  EXPECT_NEAR(track.estimate.width_m, 0.5, 0.05);
}

TEST_F(ScanPipelineTest, ConfirmsRefinesAndFliesThroughAManhole) {
  TankScene scene;
  scene.world_from_wall = Pose::from_position_yaw(Eigen::Vector3d(2.0, -1.0, 0.0), std::numbers::pi);
  scene.holes = {RoundedHole{0.4, 0.9, 0.6, 0.8, 0.15}};
  scene.add_stiffeners(0.2, 0.7, 0.2, 0.2);
  // Seen from 3 m away and 1 m to the side, as the robot ends its GVI tour.
  const Pose far = test::sensor_pose_facing_wall(scene, 3.0, -0.8, 1.5, 40.0);
  int k = 0;
  for (; k < 3; ++k) tracker_.update(scan_from(scene, far, k));
  const auto chosen = choose_manhole(tracker_.tracks(), scene.next_prior().centre_enu, RobotClearance{});
  ASSERT_TRUE(chosen.has_value());
  const OpeningCandidate confirmed = tracker_.tracks()[*chosen].estimate;

  const TraversalParams params;
  ManholeTraversal traversal(params);
  TimeNs now = 0;
  ASSERT_EQ(traversal.begin(confirmed, now), TraversalPhase::kApproach);
  Pose robot = traversal.approach_pose();  // the mission's planner flew it there
  ASSERT_EQ(traversal.update(now += kScanNs, robot), TraversalPhase::kReconfirm);
  while (traversal.phase() == TraversalPhase::kReconfirm) {
    const DetectionReport& report = scan_from(scene, robot, k++);
    traversal.observe(now += kScanNs, report.candidates);
    traversal.update(now, robot);
    ASSERT_LT(k, 20);
  }
  ASSERT_EQ(traversal.phase(), TraversalPhase::kAlign);
  const double error_refined = (traversal.opening().centre_enu - scene.hole_centre_world(0)).norm();
  EXPECT_LE(error_refined, 0.03) << "re-detected from the approach point";
  EXPECT_LT(std::acos(std::min(1.0, traversal.opening().normal_enu.dot(scene.normal_world()))),
            1.0 * std::numbers::pi / 180.0);

  robot = traversal.approach_pose();  // guidance settles on the refined axis
  ASSERT_EQ(traversal.update(now += kScanNs, robot), TraversalPhase::kThrough);
  // Follow the through-path with a 2 cm lateral error; the true opening must hold the robot box.
  const auto path = traversal.through_path();
  const Eigen::Vector3d side = traversal.opening().width_axis_enu;
  for (std::size_t i = 0; i < path.size() && traversal.phase() == TraversalPhase::kThrough; ++i) {
    robot = Pose::from_position_yaw(path[i].position_enu + 0.02 * side, path[i].yaw_rad);
    traversal.update(now += kScanNs, robot);
    const Eigen::Vector3d rel = scene.world_from_wall.inverse().transform(robot.position);
    if (std::abs(rel.x()) < 0.19) {  // the robot box overlaps the wall: it must be inside the hole
      EXPECT_LE(std::abs(rel.y() - 0.4) + 0.19, 0.3) << "would touch the rim sideways";
      EXPECT_LE(std::abs(rel.z() - 0.9) + 0.12, 0.4) << "would touch the rim vertically";
    }
  }
  EXPECT_EQ(traversal.phase(), TraversalPhase::kDone);
}

TEST_F(ScanPipelineTest, BacksOutWhenAConfirmedManholeIsNotSeenAgain) {
  TankScene scene;
  scene.holes = {RoundedHole{0.0, 0.9, 0.6, 0.8, 0.15}};
  const Pose far = test::sensor_pose_facing_wall(scene, 3.0, 0.5, 1.4, 0.0);
  for (int k = 0; k < 3; ++k) tracker_.update(scan_from(scene, far, k));
  const auto chosen = choose_manhole(tracker_.tracks(), scene.next_prior().centre_enu, RobotClearance{});
  ASSERT_TRUE(chosen.has_value());

  TankScene closed = scene;  // by the time the robot is in front of it, it is covered (a hatch, a tarpaulin)
  closed.block_hole_behind(0, 0.1, 0.1);
  TraversalParams params;  // a short budget keeps the test quick: 2 s or 20 scans
  params.reconfirm_timeout_s = 2.0;
  params.reconfirm_max_scans = 20;
  ManholeTraversal traversal(params);
  TimeNs now = 0;
  traversal.begin(tracker_.tracks()[*chosen].estimate, now);
  const Pose robot = traversal.approach_pose();
  traversal.update(now += kScanNs, robot);
  int scans = 0;
  while (traversal.phase() == TraversalPhase::kReconfirm) {
    const DetectionReport& report = scan_from(closed, robot, scans++);
    EXPECT_EQ(report.status, DetectionStatus::kOk);
    EXPECT_TRUE(report.candidates.empty());
    traversal.observe(now += kScanNs, report.candidates);
    traversal.update(now, robot);
    ASSERT_LT(scans, 100);
  }
  EXPECT_EQ(traversal.phase(), TraversalPhase::kBackOut);
  EXPECT_EQ(traversal.abort_reason(), TraversalAbort::kNotReconfirmed);
  // Arrived at 0.1 s; 20 scans at 10 Hz later both budgets (2 s, 20 scans) are spent.
  EXPECT_NEAR(ns_to_seconds(now), 0.1 + params.reconfirm_timeout_s, 0.01) << "gave up at the budget";
  EXPECT_EQ(scans, 20);
  EXPECT_EQ(traversal.update(now += kScanNs, robot), TraversalPhase::kAborted);
}

}  // namespace
}  // namespace ballast::mission

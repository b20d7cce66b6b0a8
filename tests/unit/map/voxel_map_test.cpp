#include "mission/map/voxel_map.hpp"

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "support/alloc_counter.hpp"
#include "unit/map/map_test_util.hpp"
#include "unit/map/thread_pool_runner.hpp"

namespace ballast::map {
namespace {

using test::compartment_config;
using test::make_map;
using test::quick_scan;
namespace scene = test::map_scene;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

/// A small empty map, lattice [0, 2) m³ at 0.1 m, and a sensor at its centre looking along x.
MapConfig small_config() {
  MapConfig c;
  c.bounds_world = {{0.0, 0.0, 0.0}, {1.99, 1.99, 1.99}};
  c.margin_m = 0.0;
  c.resolution_m = 0.1;
  c.max_range_m = 5.0;
  return c;
}
Pose center_pose() { return Pose::from_position_yaw({1.05, 1.05, 1.05}, 0.0); }
VoxelIndex voxel_at(const VoxelMap& m, const Eigen::Vector3d& p) {
  Index3 i;
  EXPECT_TRUE(m.grid().index_of(p, &i)) << p.transpose();
  return m.grid().linear(i);
}

TEST(MapConfig, ZeroResolutionIsRefusedNamingTheField) {
  MapConfig c = small_config();
  c.resolution_m = 0.0;
  const Status st = validate(c);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("map.resolution_m"), std::string::npos) << st.error().message;
  EXPECT_NE(st.error().message.find("got 0"), std::string::npos) << st.error().message;
  auto m = VoxelMap::create(c);
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.error().message.find("resolution_m"), std::string::npos);
}

TEST(MapConfig, BadProbabilitiesAndRangesAreRefusedNamingTheField) {
  MapConfig c = small_config();
  c.occupancy.prob_hit = 0.4;
  EXPECT_NE(validate(c).error().message.find("occupancy.prob_hit"), std::string::npos);
  c = small_config();
  c.occupancy.clamp_max = 0.3;
  EXPECT_NE(validate(c).error().message.find("occupancy.clamp_max"), std::string::npos);
  c = small_config();
  c.min_range_m = 6.0;
  EXPECT_NE(validate(c).error().message.find("min_range_m"), std::string::npos);
  c = small_config();
  c.bounds_world.max_m.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(validate(c).error().message.find("bounds_world"), std::string::npos);
}

TEST(MapConfig, MapBeyondTheVoxelLimitIsRefused) {
  MapConfig c = small_config();
  c.max_voxels = 1000;
  auto m = VoxelMap::create(c);
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.error().message.find("exceeds the limit"), std::string::npos) << m.error().message;
}

TEST(VoxelMap, LatticeCoversBoundsPlusMarginOnOctomapKeys) {
  const VoxelMap m = make_map(compartment_config(0.05, 0.2));
  // Room x: 0.013 .. 4.013 m, margin 0.2 → −0.187 .. 4.213 → keys floor(−3.74) = −4 … floor(84.26) = 84.
  EXPECT_EQ(m.grid().origin_key().x, -4);
  EXPECT_EQ(m.grid().dims().x, 89);
  EXPECT_TRUE(m.grid().bounds().contains({-0.187, -0.173, -0.189}));
  EXPECT_TRUE(m.grid().bounds().contains({4.213, 3.727, 3.211}));
  EXPECT_GE(static_cast<double>(m.memory_bytes()), VoxelMap::kBytesPerVoxel * static_cast<double>(m.voxel_count()));
}

TEST(VoxelMap, QueriesOutsideTheLatticeAnswerOutside) {
  const VoxelMap m = make_map(small_config());
  EXPECT_EQ(m.occupancy_at({5.0, 1.0, 1.0}), Occupancy::kOutside);
  EXPECT_EQ(m.occupancy_at({-0.01, 1.0, 1.0}), Occupancy::kOutside);
  EXPECT_EQ(m.occupancy_at({std::nan(""), 1.0, 1.0}), Occupancy::kOutside);
  EXPECT_EQ(m.occupancy(Index3{-1, 0, 0}), Occupancy::kOutside);
  EXPECT_EQ(m.occupancy(Index3{0, 0, 20}), Occupancy::kOutside);
  EXPECT_EQ(m.occupancy_at({1.0, 1.0, 1.0}), Occupancy::kUnknown);
}

TEST(VoxelMap, RepeatedHitsClampAtMaxAndRepeatedMissesAtMin) {
  VoxelMap m = make_map(small_config());
  const std::vector<Eigen::Vector3f> pts = {{0.5F, 0.0F, 0.0F}};  // end voxel 5 voxels along +x
  const VoxelIndex end = voxel_at(m, {1.55, 1.05, 1.05});
  const VoxelIndex mid = voxel_at(m, {1.25, 1.05, 1.05});
  ASSERT_TRUE(m.integrate_points(pts, center_pose(), 0).ok());
  EXPECT_EQ(m.log_odds(end), m.hit_log_odds());
  EXPECT_EQ(m.log_odds(mid), m.miss_log_odds());
  EXPECT_EQ(m.occupancy(end), Occupancy::kOccupied);
  EXPECT_EQ(m.occupancy(mid), Occupancy::kFree);
  // OctoMap's arithmetic: float sums, clamped after each update.
  float expect_end = m.hit_log_odds();
  float expect_mid = m.miss_log_odds();
  for (int k = 1; k < 12; ++k) {
    ASSERT_TRUE(m.integrate_points(pts, center_pose(), k).ok());
    expect_end = std::min(expect_end + m.hit_log_odds(), m.clamp_max_log_odds());
    expect_mid = std::max(expect_mid + m.miss_log_odds(), m.clamp_min_log_odds());
  }
  EXPECT_EQ(m.log_odds(end), m.clamp_max_log_odds());
  EXPECT_EQ(m.log_odds(end), expect_end);
  EXPECT_EQ(m.log_odds(mid), m.clamp_min_log_odds());
  EXPECT_EQ(m.log_odds(mid), expect_mid);
  EXPECT_NEAR(m.probability(end), 0.97, 1e-6);
  EXPECT_NEAR(m.probability(mid), 0.12, 1e-6);
  EXPECT_EQ(m.point_count(end), 12);
}

TEST(VoxelMap, VoxelHitAndMissedInOneScanGetsOneHitUpdate) {
  VoxelMap m = make_map(small_config());
  // The first return ends in the voxel the second ray passes through.
  const std::vector<Eigen::Vector3f> pts = {{0.3F, 0.0F, 0.0F}, {0.8F, 0.0F, 0.0F}};
  const ScanStats st = m.integrate_points(pts, center_pose(), 0);
  ASSERT_TRUE(st.ok());
  const VoxelIndex shared = voxel_at(m, {1.35, 1.05, 1.05});
  EXPECT_EQ(m.log_odds(shared), m.hit_log_odds());
  EXPECT_EQ(m.point_count(shared), 1);
  // Origin voxel .. 8 voxels along x, each updated once: 9 voxels.
  EXPECT_EQ(st.voxels_updated, 9U);
  EXPECT_EQ(st.returns_integrated, 2U);
}

TEST(VoxelMap, DuplicateEndpointsUpdateOnceAndCountEveryPoint) {
  VoxelMap m = make_map(small_config());
  const std::vector<Eigen::Vector3f> pts(5, Eigen::Vector3f(0.0F, 0.41F, 0.0F));
  ASSERT_TRUE(m.integrate_points(pts, center_pose(), 0).ok());
  const VoxelIndex end = voxel_at(m, {1.05, 1.46, 1.05});
  EXPECT_EQ(m.log_odds(end), m.hit_log_odds());
  EXPECT_EQ(m.point_count(end), 5);
}

TEST(VoxelMap, BoxWorldScanMakesWallsOccupiedAndInsideFree) {
  const scene::BoxWorld world = scene::compartment();
  for (double res : {0.05, 0.1}) {
    VoxelMap m = make_map(compartment_config(res));
    const Pose pose = scene::compartment_sensor_pose();
    const auto pts = quick_scan(world, pose, 64, 512);
    const ScanStats st = m.integrate_points(pts, pose, 0);
    ASSERT_TRUE(st.ok()) << st.describe();
    EXPECT_EQ(st.returns_integrated, pts.size());
    // Every return's voxel is occupied.
    for (const auto& p : pts) {
      const Eigen::Vector3d w = pose.transform(p.cast<double>());
      ASSERT_EQ(m.occupancy_at(w), Occupancy::kOccupied)
          << res << " point " << w.transpose() << " grid " << m.grid().to_grid(w).transpose();
    }
    // No voxel whose centre is a voxel or more inside the room is occupied, and rays made many of them free;
    // nothing beyond the walls is known.
    std::size_t inside_free = 0;
    std::size_t inside = 0;
    const Aabb deep_inside = world.room.inflated(-res);
    const Aabb beyond = world.room.inflated(res);
    for (VoxelIndex v = 0; v < m.voxel_count(); ++v) {
      const Eigen::Vector3d c = m.grid().center_of(v);
      if (deep_inside.contains(c)) {
        ++inside;
        ASSERT_NE(m.occupancy(v), Occupancy::kOccupied) << c.transpose();
        inside_free += m.occupancy(v) == Occupancy::kFree;
      } else if (!beyond.contains(c)) {
        ASSERT_EQ(m.occupancy(v), Occupancy::kUnknown) << c.transpose();
      }
    }
    EXPECT_GT(static_cast<double>(inside_free), 0.1 * static_cast<double>(inside)) << res;
  }
}

void expect_identical(const VoxelMap& a, const VoxelMap& b) {
  ASSERT_EQ(a.voxel_count(), b.voxel_count());
  std::size_t differences = 0;
  for (VoxelIndex v = 0; v < a.voxel_count(); ++v) {
    if (a.state_bytes()[v] != b.state_bytes()[v] || a.log_odds(v) != b.log_odds(v) ||
        a.point_count(v) != b.point_count(v)) {
      ++differences;
    }
  }
  EXPECT_EQ(differences, 0U);
}

TEST(VoxelMap, MultiThreadedIntegrationEqualsSingleThreaded) {
  const scene::BoxWorld world{scene::compartment().room, {{{1.0, 2.4, 0.011}, {1.3, 2.7, 3.011}}}};
  VoxelMap single = make_map(compartment_config(0.05));
  VoxelMap multi = make_map(compartment_config(0.05));
  test::ThreadPoolRunner pool(3);
  Pose pose = scene::compartment_sensor_pose();
  for (int k = 0; k < 4; ++k) {
    pose.position += Eigen::Vector3d(0.21, -0.13, 0.07);
    const auto pts = quick_scan(world, pose, 64, 512);
    const ScanStats a = single.integrate_points(pts, pose, k);
    const ScanStats b = multi.integrate_points(pts, pose, k, &pool);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(a.voxels_updated, b.voxels_updated);
    EXPECT_EQ(a.returns_integrated, b.returns_integrated);
  }
  expect_identical(single, multi);
}

TEST(VoxelMap, ScanLargerThanTheConfiguredMaximumIsRefused) {
  MapConfig c = small_config();
  c.max_points_per_scan = 4;
  VoxelMap m = make_map(c);
  const std::vector<Eigen::Vector3f> pts(5, Eigen::Vector3f(0.3F, 0.0F, 0.0F));
  const ScanStats st = m.integrate_points(pts, center_pose(), 7);
  EXPECT_EQ(st.outcome, ScanStats::Outcome::kRejectedTooManyPoints);
  EXPECT_NE(st.describe().find("max_points_per_scan = 4"), std::string::npos) << st.describe();
  for (VoxelIndex v = 0; v < m.voxel_count(); ++v) ASSERT_EQ(m.occupancy(v), Occupancy::kUnknown);
  EXPECT_TRUE(m.integrate_points(std::span(pts).first(4), center_pose(), 8).ok());
}

TEST(VoxelMap, NonFiniteCloseAndFarPointsAreCountedAndHandled) {
  MapConfig c = small_config();
  c.min_range_m = 0.15;
  c.max_range_m = 0.6;
  VoxelMap m = make_map(c);
  const std::vector<Eigen::Vector3f> pts = {
      {kNaN, kNaN, kNaN},    // no return
      {kInf, 0.0F, 0.0F},    // invalid
      {kNaN, 0.2F, 0.0F},    // invalid (partly NaN)
      {0.05F, 0.0F, 0.0F},   // too close
      {0.0F, 100.0F, 0.0F},  // beyond max range: carve 0.6 m along +y, no hit
      {0.0F, 0.0F, 0.4F},    // a good return
  };
  const ScanStats st = m.integrate_points(pts, center_pose(), 0);
  ASSERT_TRUE(st.ok());
  EXPECT_EQ(st.points, 6U);
  EXPECT_EQ(st.no_return_skipped, 1U);
  EXPECT_EQ(st.dropped_invalid, 2U);
  EXPECT_EQ(st.dropped_too_close, 1U);
  EXPECT_EQ(st.carved_beyond_range, 1U);
  EXPECT_EQ(st.returns_integrated, 1U);
  EXPECT_EQ(m.occupancy_at({1.05, 1.05, 1.45}), Occupancy::kOccupied);
  // The far point carved free space along +y up to (not including) the voxel at max range, nothing occupied.
  EXPECT_EQ(m.occupancy_at({1.05, 1.55, 1.05}), Occupancy::kFree);
  EXPECT_EQ(m.occupancy_at({1.05, 1.65, 1.05}), Occupancy::kUnknown);
  EXPECT_EQ(m.occupancy_at({1.05, 1.95, 1.05}), Occupancy::kUnknown);
  EXPECT_NE(st.describe().find("2 invalid"), std::string::npos) << st.describe();
}

TEST(VoxelMap, ReturnBeyondTheMapCarvesToTheEdgeWithoutAHit) {
  VoxelMap m = make_map(small_config());
  const std::vector<Eigen::Vector3f> pts = {{3.0F, 0.0F, 0.0F}};  // lattice ends at x = 2.0
  const ScanStats st = m.integrate_points(pts, center_pose(), 0);
  ASSERT_TRUE(st.ok());
  EXPECT_EQ(st.returns_outside_map, 1U);
  EXPECT_EQ(st.returns_integrated, 0U);
  EXPECT_EQ(m.occupancy_at({1.95, 1.05, 1.05}), Occupancy::kFree);
  EXPECT_EQ(m.occupancy_at({2.05, 1.05, 1.05}), Occupancy::kOutside);
}

TEST(VoxelMap, ScanWithPoseOutsideTheMapOrNotFiniteIsRefused) {
  VoxelMap m = make_map(small_config());
  const std::vector<Eigen::Vector3f> pts = {{0.3F, 0.0F, 0.0F}};
  const ScanStats outside = m.integrate_points(pts, Pose::from_position_yaw({5.0, 1.0, 1.0}, 0.0), 42);
  EXPECT_FALSE(outside.ok());
  EXPECT_EQ(outside.outcome, ScanStats::Outcome::kRejectedPoseOutside);
  EXPECT_NE(outside.describe().find("outside the map bounds"), std::string::npos) << outside.describe();
  Pose bad = center_pose();
  bad.position.x() = std::nan("");
  EXPECT_EQ(m.integrate_points(pts, bad, 0).outcome, ScanStats::Outcome::kRejectedPoseNotFinite);
  bad = center_pose();
  bad.orientation.coeffs().setZero();
  EXPECT_EQ(m.integrate_points(pts, bad, 0).outcome, ScanStats::Outcome::kRejectedPoseNotFinite);
  for (VoxelIndex v = 0; v < m.voxel_count(); ++v) ASSERT_EQ(m.occupancy(v), Occupancy::kUnknown);
}

TEST(VoxelMap, NoReturnsCarveAlongTheirBeamOnlyInValidColumns) {
  MapConfig c = small_config();
  c.no_return_carve_range_m = 0.55;
  VoxelMap m = make_map(c);
  LidarScan scan;
  scan.reset(1, 4);  // one ring, four columns: +x, +y, −x, −y; every pixel without a return
  scan.column_valid = {1, 0, 1, 1};
  scan.missing_columns = 1;
  const std::vector<Eigen::Vector3f> dirs = {{1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}};
  const ScanStats st = m.integrate_scan(scan, center_pose(), nullptr, dirs);
  ASSERT_TRUE(st.ok());
  EXPECT_EQ(st.carved_no_return, 3U);
  EXPECT_EQ(st.no_return_skipped, 1U);
  EXPECT_EQ(m.occupancy_at({1.45, 1.05, 1.05}), Occupancy::kFree);     // +x carved
  EXPECT_EQ(m.occupancy_at({1.05, 1.35, 1.05}), Occupancy::kUnknown);  // +y: column lost
  EXPECT_EQ(m.occupancy_at({0.65, 1.05, 1.05}), Occupancy::kFree);     // −x carved
  EXPECT_EQ(m.occupancy_at({1.05, 0.65, 1.05}), Occupancy::kFree);     // −y carved
  // Without directions there is nothing to carve along.
  VoxelMap plain = make_map(c);
  EXPECT_EQ(plain.integrate_scan(scan, center_pose()).no_return_skipped, 4U);
}

TEST(VoxelMap, IntegrationDoesNotAllocateAfterCreation) {
  const scene::BoxWorld world = scene::compartment();
  VoxelMap m = make_map(compartment_config(0.05));
  test::ThreadPoolRunner pool(2);
  std::vector<std::vector<Eigen::Vector3f>> scans;
  std::vector<Pose> poses;
  for (int k = 0; k < 6; ++k) {
    Pose p = scene::compartment_sensor_pose();
    p.position += Eigen::Vector3d(0.1 * k, -0.05 * k, 0.02 * k);
    poses.push_back(p);
    scans.push_back(quick_scan(world, p, 64, 256));
  }
  m.integrate_points(scans[0], poses[0], 0, &pool);  // warm-up (first use of the pool)
  test::AllocationWindow window;
  for (std::size_t k = 0; k < scans.size(); ++k) {
    ASSERT_TRUE(m.integrate_points(scans[k], poses[k], 0).ok());
    ASSERT_TRUE(m.integrate_points(scans[k], poses[k], 0, &pool).ok());
  }
  EXPECT_EQ(window.allocations(), 0U);
}

TEST(VoxelMap, ClearForgetsEverythingAndCopyFromReproducesTheMap) {
  const scene::BoxWorld world = scene::compartment();
  VoxelMap m = make_map(compartment_config(0.1));
  VoxelMap snapshot = make_map(compartment_config(0.1));
  const Pose pose = scene::compartment_sensor_pose();
  ASSERT_TRUE(m.integrate_points(quick_scan(world, pose), pose, 0).ok());
  m.mark_seen(0, 1.0);
  {
    test::AllocationWindow window;
    ASSERT_TRUE(snapshot.copy_from(m).ok());
    EXPECT_EQ(window.allocations(), 0U);
  }
  expect_identical(m, snapshot);
  EXPECT_EQ(snapshot.view_distance_mm(0), 1000);
  m.clear();
  for (VoxelIndex v = 0; v < m.voxel_count(); ++v) {
    ASSERT_EQ(m.occupancy(v), Occupancy::kUnknown);
    ASSERT_EQ(m.point_count(v), 0);
    ASSERT_EQ(m.view_distance_mm(v), VoxelMap::kUnseenMm);
  }
  VoxelMap other = make_map(compartment_config(0.05));
  EXPECT_FALSE(other.copy_from(m).ok());
}

}  // namespace
}  // namespace ballast::map

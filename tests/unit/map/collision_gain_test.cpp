// Robot-box collision and VolumeGain (queries.hpp).
#include <cmath>
#include <random>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "mission/map/map_config.hpp"
#include "mission/map/queries.hpp"
#include "mission/map/ray.hpp"
#include "support/alloc_counter.hpp"
#include "unit/map/map_test_util.hpp"

namespace ballast::map {
namespace {

using test::make_map;
using test::paint_world;
using test::room_config;
using test::room_world;

TEST(Collision, BoxAtAWallCollidesOnlyWhenItOverlapsIt) {
  VoxelMap m = make_map(room_config(0.05));
  paint_world(m, room_world());
  const RobotBox robot;  // 0.38 × 0.38 × 0.24 m + 0.1 m margin: half extent 0.29 m in x
  EXPECT_EQ(box_collision(m, {2.0, 2.0, 1.5}, robot), CollisionStatus::kFree);
  EXPECT_EQ(box_collision(m, {4.0 - 0.29 - 0.01, 2.0, 1.5}, robot), CollisionStatus::kFree);
  EXPECT_EQ(box_collision(m, {4.0 - 0.29 + 0.02, 2.0, 1.5}, robot), CollisionStatus::kOccupied);
  // Exactly touching the wall face (which lies on a voxel face) is not a collision.
  EXPECT_EQ(box_collision(m, {4.0 - 0.29, 2.0, 1.5}, robot), CollisionStatus::kFree);
  EXPECT_EQ(box_collision(m, {2.0, 2.0, 0.12 + 0.1 - 0.02}, robot), CollisionStatus::kOccupied);  // floor
  EXPECT_EQ(segment_collision(m, {2.0, 2.0, 1.5}, {3.9, 2.0, 1.5}, robot), CollisionStatus::kOccupied);
  EXPECT_EQ(segment_collision(m, {1.0, 1.0, 1.0}, {3.0, 3.0, 2.0}, robot), CollisionStatus::kFree);
}

TEST(Collision, TheAnyHeadingBoxHoldsTheBodyTurnedTo45DegreesWithItsMargin) {
  // The 0.38 m square body turned 45° reaches 0.19·√2 = 0.269 m from its centre: 0.02 m of a 0.1 m margin
  // would be left by the axis-aligned box. any_heading keeps the whole margin at every heading.
  const RobotBox robot;
  const RobotBox turning = any_heading(robot);
  EXPECT_NEAR(turning.size_m.x(), 0.38 * std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(turning.size_m.y(), 0.38 * std::sqrt(2.0), 1e-12);
  EXPECT_EQ(turning.size_m.z(), robot.size_m.z());
  EXPECT_EQ(turning.margin_m, robot.margin_m);
  for (int k = 0; k <= 8; ++k) {  // the body's reach along x at any yaw fits inside the box less its margin
    const double yaw = k * M_PI / 16.0;
    const double reach = 0.19 * (std::abs(std::cos(yaw)) + std::abs(std::sin(yaw)));
    EXPECT_LE(reach, turning.half_extents_m().x() - turning.margin_m + 1e-12) << yaw;
  }
  VoxelMap m = make_map(room_config(0.05));
  paint_world(m, room_world());
  const Eigen::Vector3d near_wall{4.0 - 0.30, 2.0, 1.5};  // free for the axis-aligned box, not when turning
  EXPECT_EQ(box_collision(m, near_wall, robot), CollisionStatus::kFree);
  EXPECT_EQ(box_collision(m, near_wall, turning), CollisionStatus::kOccupied);
}

TEST(Collision, AStepClearFindsTheNearestFreePointAndSaysWhenThereIsNone) {
  // The turning box 0.30 m from the wall at x = 4.0 overlaps it (reach 0.27 + 0.05 margin): the nearest free
  // centre is straight away from the wall, the first lattice step that clears it (x ≤ 4.0 − 0.3187).
  VoxelMap m = make_map(room_config(0.05));
  paint_world(m, room_world());
  const RobotBox turning = turning_box(RobotBox{});
  const Eigen::Vector3d near_wall{4.0 - 0.30, 2.0, 1.5};
  ASSERT_EQ(box_collision(m, near_wall, turning), CollisionStatus::kOccupied);
  const auto out = nearest_free_position(m, near_wall, turning, 0.3, 0.025);
  ASSERT_TRUE(out.has_value());
  EXPECT_NEAR(out->x(), 4.0 - 0.325, 1e-9);  // one step of 0.025 m
  EXPECT_NEAR(out->y(), 2.0, 1e-9);
  EXPECT_NEAR(out->z(), 1.5, 1e-9);
  EXPECT_EQ(box_collision(m, *out, turning), CollisionStatus::kFree);
  // Already free: the point itself.
  const auto here = nearest_free_position(m, {2.0, 2.0, 1.5}, turning, 0.3, 0.025);
  ASSERT_TRUE(here.has_value());
  EXPECT_EQ(*here, Eigen::Vector3d(2.0, 2.0, 1.5));
  // Out of reach, and a pocket the box cannot fit anywhere: no answer rather than a point in collision.
  EXPECT_FALSE(nearest_free_position(m, near_wall, turning, 0.02, 0.025).has_value());
  test::map_scene::BoxWorld pocket = room_world();
  pocket.obstacles.push_back({{0.0, 0.0, 0.0}, {4.0, 4.0, 1.3}});
  pocket.obstacles.push_back({{0.0, 0.0, 1.7}, {4.0, 4.0, 3.0}});  // a 0.4 m slot: the 0.44 m tall box never fits
  VoxelMap slot = make_map(room_config(0.05));
  paint_world(slot, pocket);
  EXPECT_FALSE(nearest_free_position(slot, {2.0, 2.0, 1.5}, turning, 0.3, 0.025).has_value());
  EXPECT_FALSE(nearest_free_position(m, near_wall, turning, 0.3, 0.0).has_value());  // bad step
}

test::map_scene::BoxWorld wall_with_door(double door_width_m) {
  // A 0.2 m wall at x = 2.0 … 2.2 with a door centred at y = 2.0, z 1.0 … 1.8.
  test::map_scene::BoxWorld w = room_world();
  const double y0 = 2.0 - 0.5 * door_width_m;
  const double y1 = 2.0 + 0.5 * door_width_m;
  w.obstacles.push_back({{2.0, 0.0, 0.0}, {2.2, y0, 3.0}});
  w.obstacles.push_back({{2.0, y1, 0.0}, {2.2, 4.0, 3.0}});
  w.obstacles.push_back({{2.0, y0, 0.0}, {2.2, y1, 1.0}});
  w.obstacles.push_back({{2.0, y0, 1.8}, {2.2, y1, 3.0}});
  return w;
}

TEST(Collision, DoorwayNarrowerThanTheRobotBlocksItAndAWiderOnePasses) {
  const Eigen::Vector3d before(1.2, 2.0, 1.4);
  const Eigen::Vector3d after(3.0, 2.0, 1.4);
  VoxelMap narrow = make_map(room_config(0.05));
  paint_world(narrow, wall_with_door(0.5));  // 0.5 m < 0.58 m robot + margins
  const RobotBox robot;
  EXPECT_EQ(box_collision(narrow, before, robot), CollisionStatus::kFree);
  EXPECT_EQ(box_collision(narrow, after, robot), CollisionStatus::kFree);
  EXPECT_EQ(segment_collision(narrow, before, after, robot), CollisionStatus::kOccupied);
  RobotBox bare = robot;
  bare.margin_m = 0.0;  // 0.38 m fits a 0.5 m door
  EXPECT_EQ(segment_collision(narrow, before, after, bare), CollisionStatus::kFree);
  VoxelMap wide = make_map(room_config(0.05));
  paint_world(wide, wall_with_door(0.8));
  EXPECT_EQ(segment_collision(wide, before, after, robot), CollisionStatus::kFree);
  // Off-centre in the wide door by 0.15 m still fits (0.8 − 0.58 = 0.22 m of play), by 0.15 m in z does not
  // (door 0.8 m high, robot 0.44 m: 0.36 m of play, centre at 1.4 → 1.58 + 0.22 > 1.8).
  EXPECT_EQ(segment_collision(wide, before + Eigen::Vector3d(0, 0.1, 0), after + Eigen::Vector3d(0, 0.1, 0), robot),
            CollisionStatus::kFree);
  EXPECT_EQ(segment_collision(wide, before + Eigen::Vector3d(0, 0, 0.2), after + Eigen::Vector3d(0, 0, 0.2), robot),
            CollisionStatus::kOccupied);
}

TEST(Collision, AVoxelThatHeldEnoughReturnsStaysAnObstacleWhenTheRaysBesideItFreeIt) {
  // A thin structure in one voxel: 4 scans put a return in it, then 40 scans pass through it to the wall behind and
  // free it (OctoMap's update). With hold_after_returns 4 the voxel stays an obstacle for the collision queries; off,
  // the box through it is free.
  const Pose sensor = Pose::from_position_yaw({1.0, 2.0, 1.5}, 0.0);
  const Eigen::Vector3f thin(2.02F, 0.02F, 0.02F);    // in the voxel [3.00, 3.05) × [2.00, 2.05) × [1.50, 1.55)
  const Eigen::Vector3f wall(2.95F, 0.035F, 0.035F);  // at x 3.95; the ray to it passes through that voxel
  for (const std::uint32_t hold : {0U, 4U}) {
    MapConfig config = room_config(0.05);
    config.hold_after_returns = hold;
    VoxelMap m = make_map(config);
    paint_world(m, room_world());
    Index3 i;
    ASSERT_TRUE(m.grid().index_of({3.02, 2.02, 1.52}, &i));
    const VoxelIndex v = m.grid().linear(i);
    for (int k = 0; k < 4; ++k) ASSERT_TRUE(m.integrate_points(std::vector<Eigen::Vector3f>{thin}, sensor, 0).ok());
    EXPECT_EQ(m.occupancy(v), Occupancy::kOccupied);
    EXPECT_EQ(m.point_count(v), 4U);
    for (int k = 0; k < 40; ++k) ASSERT_TRUE(m.integrate_points(std::vector<Eigen::Vector3f>{wall}, sensor, 0).ok());
    EXPECT_EQ(m.occupancy(v), Occupancy::kFree) << "the rays beside it freed it";
    EXPECT_EQ(m.held(v), hold != 0);
    RobotBox bare;
    bare.margin_m = 0.0;
    const CollisionStatus want = hold != 0 ? CollisionStatus::kOccupied : CollisionStatus::kFree;
    EXPECT_EQ(box_collision(m, {3.1, 2.1, 1.5}, bare), want) << hold;
    EXPECT_EQ(segment_collision(m, {2.5, 2.5, 1.5}, {3.5, 1.5, 1.5}, bare), want) << hold;
    // A saved map restored: the count brings the hold back.
    VoxelMap restored = make_map(config);
    ASSERT_TRUE(restored.copy_from(m).ok());
    restored.set_point_count(v, 0);
    EXPECT_FALSE(restored.held(v));
    restored.set_point_count(v, m.point_count(v));
    EXPECT_EQ(restored.held(v), hold != 0);
  }
  MapConfig bad = room_config(0.05);
  bad.hold_after_returns = 70000;
  const Status st = validate(bad);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("hold_after_returns"), std::string::npos) << st.error().message;
}

TEST(Collision, UnknownSpaceIsNotFreeUnlessToldAndOutsideNeverIs) {
  const VoxelMap m = make_map(room_config(0.05));  // nothing known
  const RobotBox robot;
  EXPECT_EQ(box_collision(m, {2.0, 2.0, 1.5}, robot), CollisionStatus::kUnknown);
  EXPECT_EQ(segment_collision(m, {1.0, 2.0, 1.5}, {3.0, 2.0, 1.5}, robot), CollisionStatus::kUnknown);
  EXPECT_EQ(box_collision(m, {2.0, 2.0, 1.5}, robot, {.unknown_is_free = true}), CollisionStatus::kFree);
  EXPECT_EQ(box_collision(m, {4.2, 2.0, 1.5}, robot, {.unknown_is_free = true}), CollisionStatus::kOutside);
  EXPECT_EQ(box_collision(m, {std::nan(""), 2.0, 1.5}, robot), CollisionStatus::kOutside);
  EXPECT_EQ(box_collision(m, {50.0, 2.0, 1.5}, robot), CollisionStatus::kOutside);
}

TEST(Collision, SweptBoxFindsAThinWallBetweenFreeEndpoints) {
  test::map_scene::BoxWorld w = room_world();
  w.obstacles.push_back({{2.0, 0.0, 0.0}, {2.05, 4.0, 3.0}});  // one voxel thick
  VoxelMap m = make_map(room_config(0.05));
  paint_world(m, w);
  const RobotBox robot;
  EXPECT_EQ(box_collision(m, {1.5, 2.0, 1.5}, robot), CollisionStatus::kFree);
  EXPECT_EQ(box_collision(m, {2.6, 2.0, 1.5}, robot), CollisionStatus::kFree);
  EXPECT_EQ(segment_collision(m, {1.5, 2.0, 1.5}, {2.6, 2.0, 1.5}, robot), CollisionStatus::kOccupied);
  // Diagonally, too.
  EXPECT_EQ(segment_collision(m, {1.5, 1.0, 1.0}, {2.6, 3.0, 2.0}, robot), CollisionStatus::kOccupied);
}

TEST(Collision, SweptBoxMatchesDenseSamplingOnRandomMaps) {
  VoxelMap m = make_map(room_config(0.1));
  std::mt19937 rng(3);
  std::bernoulli_distribution occupied(0.002);
  for (VoxelIndex v = 0; v < m.voxel_count(); ++v) {
    m.set_log_odds(v, occupied(rng) ? m.clamp_max_log_odds() : m.clamp_min_log_odds());
  }
  std::uniform_real_distribution<double> x(0.5, 3.5);
  std::uniform_real_distribution<double> z(0.5, 2.5);
  const RobotBox robot{{0.38, 0.38, 0.24}, 0.05};
  RobotBox shrunk = robot;
  shrunk.margin_m -= 0.003;
  RobotBox grown = robot;
  grown.margin_m += 0.003;
  int disagreements = 0;
  int occupied_count = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::Vector3d a(x(rng), x(rng), z(rng));
    const Eigen::Vector3d b = a + Eigen::Vector3d(x(rng) - 2.0, x(rng) - 2.0, z(rng) - 1.5) * 0.5;
    const CollisionStatus swept = segment_collision(m, a, b, robot);
    // Dense sampling (steps of 2 mm) with a slightly smaller and a slightly larger box brackets the truth.
    auto sampled = [&](const RobotBox& box) {
      const int n = static_cast<int>((b - a).norm() / 0.002) + 1;
      for (int k = 0; k <= n; ++k) {
        if (box_collision(m, a + (b - a) * (static_cast<double>(k) / n), box) == CollisionStatus::kOccupied) {
          return true;
        }
      }
      return false;
    };
    const bool hit = swept == CollisionStatus::kOccupied;
    occupied_count += hit;
    if (sampled(shrunk) && !hit) ++disagreements;  // missed a collision
    if (!sampled(grown) && hit) ++disagreements;   // reported one that is not there
  }
  EXPECT_EQ(disagreements, 0);
  EXPECT_GT(occupied_count, 20);
  EXPECT_LT(occupied_count, 280);
}

TEST(Collision, ChecksDoNotAllocate) {
  VoxelMap m = make_map(room_config(0.05));
  paint_world(m, wall_with_door(0.8));
  test::AllocationWindow window;
  int free_count = 0;
  for (int k = 0; k < 200; ++k) {
    free_count +=
        segment_collision(m, {1.2, 2.0, 1.4}, {3.0, 2.0 + 0.001 * k, 1.4}, RobotBox{}) == CollisionStatus::kFree;
  }
  EXPECT_EQ(window.allocations(), 0U);
  EXPECT_GT(free_count, 0);
}

// ---- VolumeGain ---------------------------------------------------------------------------------------------

LidarRays sparse_rays(double range_m) {
  auto r = LidarRays::uniform(-M_PI / 4, M_PI / 4, 9, 36, range_m);
  EXPECT_TRUE(r.ok());
  return std::move(r).value();
}

/// Reference: the unknown voxels the rays pass before an occupied one, walked with Index3 arithmetic.
std::set<VoxelIndex> reference_volume_gain(const VoxelMap& m, const LidarRays& rays, const Pose& pose) {
  std::set<VoxelIndex> out;
  const Eigen::Vector3d o = m.grid().to_grid(pose.position);
  const Index3 dims = m.grid().dims();
  for (const auto& d : rays.directions_sensor()) {
    const Eigen::Vector3d end = o + pose.orientation * d.cast<double>() * (rays.range_m() * m.grid().inv_resolution());
    walk_grid_ray(make_grid_ray(o, end, &dims), [&](const Index3& i) {
      const Occupancy s = m.occupancy(i);
      if (s == Occupancy::kUnknown) out.insert(m.grid().linear(i));
      return s != Occupancy::kOccupied;
    });
  }
  return out;
}

TEST(VolumeGain, CountsUniqueUnknownVoxelsUpToTheFirstObstacle) {
  VoxelMap m = make_map(room_config(0.1));
  // Known: a free 1 m cube around the sensor and an occupied slab at x = 2.6 m; the rest unknown.
  for (VoxelIndex v = 0; v < m.voxel_count(); ++v) {
    const Eigen::Vector3d c = m.grid().center_of(v);
    if ((c - Eigen::Vector3d(2.0, 2.0, 1.5)).cwiseAbs().maxCoeff() < 0.5) m.set_log_odds(v, m.clamp_min_log_odds());
    if (std::abs(c.x() - 2.65) < 0.01) m.set_log_odds(v, m.clamp_max_log_odds());
  }
  const LidarRays rays = sparse_rays(2.0);
  VoxelSet gain(m.voxel_count(), 200'000);
  const Pose pose = Pose::from_position_yaw({2.0, 2.0, 1.5}, 0.2);
  const std::size_t n = volume_gain(m, rays, pose, gain);
  const std::set<VoxelIndex> want = reference_volume_gain(m, rays, pose);
  ASSERT_GT(n, 0U);
  EXPECT_EQ(n, want.size());
  EXPECT_EQ(std::set<VoxelIndex>(gain.indices().begin(), gain.indices().end()), want);
  for (VoxelIndex v : gain.indices()) {
    ASSERT_EQ(m.occupancy(v), Occupancy::kUnknown);
    ASSERT_LT(m.grid().center_of(v).x(), 2.7);  // nothing behind the slab
  }
  // Restricted to a region: a subset, all inside.
  const IndexBox region = m.grid().index_box_of({{0.0, 0.0, 0.0}, {2.0, 4.0, 3.0}});
  const std::size_t in_region = volume_gain(m, rays, pose, gain, &region);
  EXPECT_GT(in_region, 0U);
  EXPECT_LT(in_region, n);
  for (VoxelIndex v : gain.indices()) ASSERT_TRUE(region.contains(m.grid().unlinear(v)));
}

TEST(VolumeGain, IsZeroInAKnownMapAndOutsideTheMap) {
  VoxelMap m = make_map(room_config(0.1));
  paint_world(m, room_world());
  const LidarRays rays = sparse_rays(3.0);
  VoxelSet gain(m.voxel_count(), 200'000);
  EXPECT_EQ(volume_gain(m, rays, Pose::from_position_yaw({2.0, 2.0, 1.5}, 0.0), gain), 0U);
  EXPECT_EQ(volume_gain(m, rays, Pose::from_position_yaw({20.0, 2.0, 1.5}, 0.0), gain), 0U);
}

TEST(VolumeGain, StaysInsideTheLatticeWhenACutRayEndsOnAVoxelEdge) {
  // The reported case (ray_test.cpp ClippedRayCutOnAVoxelEdgeStaysInsideTheLattice, through the query): the sim18
  // map's lattice at 0.05 m in x and z (origin keys −20, 101 voxels in z), an unknown map, the sensor at
  // (2.789, 1.570, 2.061) m. A 45° ray down the xz-plane leaves the lattice through its floor exactly on an x face;
  // the walk used to step to z = −1: an out-of-bounds read of the state and a write into the VoxelSet.
  MapConfig c;
  c.bounds_world = {{-1.0, 1.0, -1.0}, {25.04, 2.0, 4.04}};
  c.margin_m = 0.0;
  c.resolution_m = 0.05;
  VoxelMap m = make_map(c);
  ASSERT_EQ(m.grid().origin_key().x, -20);
  ASSERT_EQ(m.grid().origin_key().z, -20);
  ASSERT_EQ(m.grid().dims().z, 101);
  const LidarRays rays = LidarRays::uniform(-M_PI / 4, M_PI / 4, 16, 48, 5.0).value();
  VoxelSet set(m.voxel_count(), 200'000);
  const Pose pose{{2.7888588922833066, 1.5703231127849673, 2.0611415346340505}, Eigen::Quaterniond::Identity()};
  const std::size_t n = volume_gain(m, rays, pose, set);
  EXPECT_GT(n, 1000U);
  EXPECT_FALSE(set.overflowed());
  for (const VoxelIndex v : set.indices()) ASSERT_LT(v, m.voxel_count());
  // The ray's last voxel, on the floor of the lattice under its cut point, is counted.
  Index3 floor_voxel;
  ASSERT_TRUE(m.grid().index_of({2.7888588922833066 + 3.0411, 1.5703231127849673, -0.9999}, &floor_voxel));
  EXPECT_TRUE(set.contains(m.grid().linear(floor_voxel)));
  // Every voxel counted is one a reference walk of the same rays visits inside the lattice.
  const std::set<VoxelIndex> want = reference_volume_gain(m, rays, pose);
  EXPECT_EQ(std::set<VoxelIndex>(set.indices().begin(), set.indices().end()), want);
}

TEST(VolumeGain, QueriesDoNotAllocate) {
  const VoxelMap m = make_map(room_config(0.1));
  auto beams = LidarRays::from_beam_altitudes(test::map_scene::uniform_altitudes_deg(64, 90.0), 8, 90, 3.0);
  ASSERT_TRUE(beams.ok());
  VoxelSet gain(m.voxel_count(), 200'000);
  test::AllocationWindow window;
  std::size_t total = 0;
  for (int k = 0; k < 10; ++k) total += volume_gain(m, *beams, Pose::from_position_yaw({2.0, 2.0, 1.5}, 0.1 * k), gain);
  EXPECT_EQ(window.allocations(), 0U);
  EXPECT_GT(total, 0U);
}

}  // namespace
}  // namespace ballast::map

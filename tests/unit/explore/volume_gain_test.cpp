// unique_volume_gain: the map's VolumeGain query, with rays cut inside the lattice (volume_gain.hpp says why).
#include "mission/explore/volume_gain.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "unit/explore/explore_scene.hpp"

namespace ballast::mission {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(UniqueVolumeGain, EqualsTheMapsQueryWhenNoRayLeavesTheLattice) {
  const test::explore::BoxWorld world = test::explore::pillar_room();
  map::VoxelMap m = test::make_map(test::explore::room_map_config(world, 0.1, 3.0));  // 3 m of lattice margin
  test::explore::Scanner scanner;
  scanner.scan(m, world, {1.0, 1.0, 1.2});
  const map::LidarRays rays = map::LidarRays::uniform(-44.0 * kDeg, 44.0 * kDeg, 12, 40, 2.5).value();
  map::VoxelSet ours(m.voxel_count(), 100000);
  map::VoxelSet theirs(m.voxel_count(), 100000);
  const map::IndexBox region = m.grid().index_box_of(world.room);
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(1.0, 1.0, 1.2), Eigen::Vector3d(3.6, 3.0, 2.5),
                                   Eigen::Vector3d(0.5, 3.2, 0.4), Eigen::Vector3d(2.0, 0.4, 1.5)}) {
    const Pose pose(p, Eigen::Quaterniond(Eigen::AngleAxisd(1.3 * kDeg, Eigen::Vector3d::UnitZ())));
    for (const map::IndexBox* r : {static_cast<const map::IndexBox*>(nullptr), &region}) {
      const std::size_t n = unique_volume_gain(m, rays, pose, ours, r);
      EXPECT_EQ(n, map::volume_gain(m, rays, pose, theirs, r));
      EXPECT_GT(n, 0U);
      for (const map::VoxelIndex v : theirs.indices()) ASSERT_TRUE(ours.contains(v));
    }
  }
  EXPECT_EQ(unique_volume_gain(m, rays, Pose::from_position_yaw({40.0, 1.0, 1.0}, 0.0), ours), 0U);
}

TEST(UniqueVolumeGain, DiffersFromTheMapsQueryOnlyInTheLastVoxelsOfCutRays) {
  // Rays leaving the lattice are cut 10⁻³ voxel earlier than the map cuts them: at most their last voxel differs.
  const test::explore::BoxWorld world = test::explore::pillar_room();
  map::VoxelMap m = test::make_map(test::explore::room_map_config(world, 0.1));
  const map::LidarRays rays = map::LidarRays::uniform(-44.0 * kDeg, 44.0 * kDeg, 12, 40, 6.0).value();
  map::VoxelSet ours(m.voxel_count(), 200000);
  map::VoxelSet theirs(m.voxel_count(), 200000);
  const Pose pose(Eigen::Vector3d(1.0, 1.0, 1.2),
                  Eigen::Quaterniond(Eigen::AngleAxisd(1.3 * kDeg, Eigen::Vector3d::UnitZ())));
  const auto n = static_cast<double>(unique_volume_gain(m, rays, pose, ours));
  const auto want = static_cast<double>(map::volume_gain(m, rays, pose, theirs));
  EXPECT_GT(n, 1000.0);
  EXPECT_LE(std::abs(n - want), static_cast<double>(rays.directions_sensor().size()));
  EXPECT_LT(std::abs(n - want) / want, 0.01);
}

TEST(UniqueVolumeGain, StaysInsideTheLatticeWhenACutRayEndsOnAVoxelEdge) {
  // The case that made map::volume_gain step outside the lattice: the sim18 map's lattice at 0.05 m along x and z,
  // a 45° ray down in the xz-plane from (2.789, 1.570, 2.061) m whose cut point at the floor of the lattice lands
  // on a voxel edge (x exactly on a face after quantisation).
  map::MapConfig c;
  c.bounds_world = {{-1.0, 1.0, -1.0}, {25.04, 2.0, 4.04}};
  c.margin_m = 0.0;
  c.resolution_m = 0.05;
  map::VoxelMap m = test::make_map(c);
  ASSERT_EQ(m.grid().origin_key().x, -20);
  ASSERT_EQ(m.grid().origin_key().z, -20);
  ASSERT_EQ(m.grid().dims().z, 101);
  const map::LidarRays rays = map::LidarRays::uniform(-45.0 * kDeg, 45.0 * kDeg, 16, 48, 5.0).value();
  map::VoxelSet set(m.voxel_count(), 200000);
  const Pose pose{{2.7888588922833066, 1.5703231127849673, 2.0611415346340505}, Eigen::Quaterniond::Identity()};
  const std::size_t n = unique_volume_gain(m, rays, pose, set);
  EXPECT_GT(n, 1000U);
  for (const map::VoxelIndex v : set.indices()) ASSERT_LT(v, m.voxel_count());
  // The 45° ray reaches the floor of the lattice: the voxel under its cut point is counted.
  map::Index3 floor_voxel;
  ASSERT_TRUE(m.grid().index_of({2.7888588922833066 + 3.0411, 1.5703231127849673, -0.9999}, &floor_voxel));
  EXPECT_TRUE(set.contains(m.grid().linear(floor_voxel)));
}

}  // namespace
}  // namespace ballast::mission

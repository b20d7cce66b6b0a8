// NotFreeTable: summed-volume counts of not-free voxels, and robot-box / swept-box checks that give the map's
// answers (map::box_collision, map::segment_collision with unknown = not free).
#include "mission/explore/not_free_table.hpp"

#include <cmath>
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include "mission/explore/sampler.hpp"
#include "support/alloc_counter.hpp"
#include "unit/explore/explore_scene.hpp"

namespace ballast::mission {
namespace {

using Eigen::Vector3d;
namespace ex = test::explore;

bool map_box_free(const map::VoxelMap& m, const Vector3d& c, const map::RobotBox& robot) {
  return map::box_collision(m, c, robot) == map::CollisionStatus::kFree;
}
bool map_segment_free(const map::VoxelMap& m, const Vector3d& a, const Vector3d& b, const map::RobotBox& robot) {
  return map::segment_collision(m, a, b, robot) == map::CollisionStatus::kFree;
}

Vector3d uniform_in(SampleStream& rng, const map::Aabb& box);

/// The pillar room at `resolution_m`, known (free room, occupied pillar and walls) except for 30 unknown blocks of
/// 0.1 … 0.6 m scattered through the room: free space, obstacles and unknown holes side by side.
map::VoxelMap blotched_room(double resolution_m) {
  const ex::BoxWorld world = ex::pillar_room();
  map::VoxelMap m = test::make_map(ex::room_map_config(world, resolution_m));
  SampleStream rng(3, 0);
  std::vector<map::Aabb> holes;
  for (int k = 0; k < 30; ++k) {
    const Vector3d c = uniform_in(rng, world.room);
    const Vector3d size = Vector3d::Constant(0.1) + 0.5 * Vector3d(rng.uniform01(), rng.uniform01(), rng.uniform01());
    holes.push_back(map::Aabb::from_center_size(c, size));
  }
  for (map::VoxelIndex v = 0; v < m.voxel_count(); ++v) {
    const Vector3d c = m.grid().center_of(v);
    bool hole = false;
    for (const map::Aabb& h : holes) hole = hole || h.contains(c);
    if (hole) continue;
    bool free = world.room.contains(c);
    for (const auto& o : world.obstacles) free = free && !o.contains(c);
    m.set_log_odds(v, free ? m.clamp_min_log_odds() : m.clamp_max_log_odds());
  }
  return m;
}

Vector3d uniform_in(SampleStream& rng, const map::Aabb& box) {
  const Vector3d e = box.size_m();
  return box.min_m + Vector3d(rng.uniform01() * e.x(), rng.uniform01() * e.y(), rng.uniform01() * e.z());
}

TEST(NotFreeTable, CountsEqualABruteForceCount) {
  map::VoxelMap m = blotched_room(0.1);
  const map::IndexBox region{{3, 2, 1}, {40, 33, 28}};
  NotFreeTable table(200'000);
  ASSERT_TRUE(table.build(m, region));
  SampleStream rng(5, 0);
  const std::span<const std::uint8_t> state = m.state_bytes();
  for (int trial = 0; trial < 300; ++trial) {
    auto draw = [&](std::int32_t lo, std::int32_t hi) {
      return lo + static_cast<std::int32_t>(rng.uniform01() * (hi - lo + 1));
    };
    map::IndexBox b;
    b.min = {draw(3, 39), draw(2, 32), draw(1, 27)};
    b.max_exclusive = {draw(b.min.x, 40), draw(b.min.y, 33), draw(b.min.z, 28)};
    std::uint32_t want = 0;
    for (std::int32_t z = b.min.z; z < b.max_exclusive.z; ++z)
      for (std::int32_t y = b.min.y; y < b.max_exclusive.y; ++y)
        for (std::int32_t x = b.min.x; x < b.max_exclusive.x; ++x) {
          const std::uint8_t s = state[m.grid().linear({x, y, z})];
          want += (s & map::VoxelMap::kStateKnown) == 0 || (s & map::VoxelMap::kStateOccupied) != 0 ? 1U : 0U;
        }
    ASSERT_EQ(table.count(b), want) << "trial " << trial;
  }
}

TEST(NotFreeTable, BoxChecksGiveTheMapsAnswer) {
  for (const double r : {0.1, 0.05}) {
    map::VoxelMap m = blotched_room(r);
    NotFreeTable table(4'000'000);
    ASSERT_TRUE(table.build(m, m.grid().full_box()));
    const map::RobotBox robot;
    map::RobotBox bare = robot;
    bare.margin_m = 0.0;
    SampleStream rng(7, 1);
    const map::Aabb lattice = m.grid().bounds();
    int free = 0, blocked = 0;
    for (int trial = 0; trial < 4000; ++trial) {
      Vector3d c = uniform_in(rng, lattice.inflated(0.2));  // some boxes leave the lattice
      if (trial % 4 == 0) {
        // A box face exactly on a voxel face (within rounding): the touching neighbour does not count.
        const Vector3d g = (c / r).array().round() * r;
        c = g + robot.half_extents_m();
      }
      const map::RobotBox& rb = trial % 3 == 0 ? bare : robot;
      const bool want = map_box_free(m, c, rb);
      ASSERT_EQ(table.box_free(m, c, rb), want) << "r " << r << " trial " << trial << " at " << c.transpose();
      (want ? free : blocked) += 1;
    }
    EXPECT_GT(free, 200) << r;
    EXPECT_GT(blocked, 200) << r;
  }
}

TEST(NotFreeTable, AHeldVoxelIsNotFreeForTheTableAsForTheMap) {
  // With MapConfig::hold_after_returns, a free voxel that has held that many LiDAR returns is an obstacle for the
  // collision checks: the table (VE's fast path) must say what box_collision says.
  const ex::BoxWorld world = ex::pillar_room();
  map::MapConfig config = ex::room_map_config(world, 0.1);
  config.hold_after_returns = 3;
  map::VoxelMap m = test::make_map(config);
  map::VoxelMap plain = test::make_map(ex::room_map_config(world, 0.1));
  for (map::VoxelIndex v = 0; v < m.voxel_count(); ++v) {
    const Vector3d c = m.grid().center_of(v);
    bool free = world.room.contains(c);
    for (const auto& o : world.obstacles) free = free && !o.contains(c);
    m.set_log_odds(v, free ? m.clamp_min_log_odds() : m.clamp_max_log_odds());
    plain.set_log_odds(v, free ? m.clamp_min_log_odds() : m.clamp_max_log_odds());
  }
  SampleStream rng(11, 0);
  int held = 0;
  for (int k = 0; k < 300; ++k) {
    map::Index3 i;
    ASSERT_TRUE(m.grid().index_of(uniform_in(rng, world.room), &i));
    const map::VoxelIndex v = m.grid().linear(i);
    if (m.occupancy(v) != map::Occupancy::kFree) continue;
    m.set_point_count(v, 2);
    EXPECT_FALSE(m.held(v));
    m.set_point_count(v, 3);
    EXPECT_TRUE(m.held(v));
    EXPECT_EQ(m.occupancy(v), map::Occupancy::kFree);  // its occupancy is the map's, only collisions change
    ++held;
  }
  ASSERT_GT(held, 100);
  NotFreeTable table(4'000'000);
  ASSERT_TRUE(table.build(m, m.grid().full_box()));
  const map::RobotBox robot;
  int blocked_by_held = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const Vector3d c = uniform_in(rng, world.room);
    const bool want = map_box_free(m, c, robot);
    ASSERT_EQ(table.box_free(m, c, robot), want) << "trial " << trial << " at " << c.transpose();
    if (!want && map_box_free(plain, c, robot)) ++blocked_by_held;
  }
  EXPECT_GT(blocked_by_held, 100);
}

TEST(NotFreeTable, SweptBoxChecksGiveTheMapsAnswer) {
  for (const double r : {0.1, 0.05}) {
    map::VoxelMap m = blotched_room(r);
    NotFreeTable table(4'000'000);
    ASSERT_TRUE(table.build(m, m.grid().full_box()));
    const map::RobotBox robot;
    SampleStream rng(9, 2);
    const map::Aabb room = ex::pillar_room().room;
    int free = 0, blocked = 0;
    for (int trial = 0; trial < 3000; ++trial) {
      const Vector3d a = uniform_in(rng, room);
      Vector3d d(rng.uniform01() - 0.5, rng.uniform01() - 0.5, rng.uniform01() - 0.5);
      if (trial % 5 == 0) d = d.cwiseProduct(Vector3d(1.0, 0.0, 0.0));  // axis-aligned
      if (trial % 5 == 1) d = Vector3d(d.x(), d.x(), 0.0);              // 45° diagonal
      if (d.norm() < 1e-9) continue;
      const Vector3d b = a + d.normalized() * (0.05 + 2.0 * rng.uniform01());
      const bool want = map_segment_free(m, a, b, robot);
      ASSERT_EQ(table.segment_free(m, a, b, robot), want)
          << "r " << r << " trial " << trial << ": " << a.transpose() << " -> " << b.transpose();
      (want ? free : blocked) += 1;
    }
    EXPECT_GT(free, 300) << r;
    EXPECT_GT(blocked, 300) << r;
  }
}

TEST(NotFreeTable, OutsideItsRegionTheMapAnswers) {
  map::VoxelMap m = blotched_room(0.1);
  NotFreeTable table(1'000'000);
  ASSERT_TRUE(table.build(m, m.grid().index_box_of({{0.5, 0.5, 0.5}, {2.0, 2.0, 2.0}})));
  const map::RobotBox robot;
  SampleStream rng(11, 3);
  const map::Aabb lattice = m.grid().bounds();
  for (int trial = 0; trial < 1000; ++trial) {
    const Vector3d a = uniform_in(rng, lattice);
    const Vector3d b = uniform_in(rng, lattice);
    ASSERT_EQ(table.box_free(m, a, robot), map_box_free(m, a, robot)) << trial;
    ASSERT_EQ(table.segment_free(m, a, b, robot), map_segment_free(m, a, b, robot)) << trial;
  }
  EXPECT_FALSE(table.box_free(m, {std::nan(""), 1.0, 1.0}, robot));
  EXPECT_FALSE(table.segment_free(m, {1.0, 1.0, 1.0}, {1.0, std::nan(""), 1.0}, robot));
}

TEST(NotFreeTable, RefusesARegionBeyondItsCapacityAndThenUsesTheMap) {
  map::VoxelMap m = blotched_room(0.1);
  NotFreeTable table(1000);
  EXPECT_FALSE(table.build(m, m.grid().full_box()));
  EXPECT_FALSE(table.built());
  const map::RobotBox robot;
  SampleStream rng(17, 5);
  int free = 0;
  for (int k = 0; k < 300; ++k) {
    const Vector3d a = uniform_in(rng, ex::pillar_room().room);
    const Vector3d b = uniform_in(rng, ex::pillar_room().room);
    ASSERT_EQ(table.box_free(m, a, robot), map_box_free(m, a, robot)) << k;
    ASSERT_EQ(table.segment_free(m, a, b, robot), map_segment_free(m, a, b, robot)) << k;
    free += map_box_free(m, a, robot) ? 1 : 0;
  }
  EXPECT_GT(free, 0);
  EXPECT_FALSE(table.box_free(m, {2.9, 1.7, 1.2}, robot));  // inside the pillar
}

TEST(NotFreeTable, BuildAndChecksDoNotAllocate) {
  map::VoxelMap m = blotched_room(0.1);
  NotFreeTable table(4'000'000);
  const map::RobotBox robot;
  SampleStream rng(13, 4);
  const map::Aabb room = ex::pillar_room().room;
  const test::AllocationWindow window;
  ASSERT_TRUE(table.build(m, m.grid().full_box()));
  int free = 0;
  for (int k = 0; k < 200; ++k) {
    const Vector3d a = uniform_in(rng, room);
    free += table.box_free(m, a, robot) && table.segment_free(m, a, a + Vector3d(0.7, 0.3, 0.1), robot) ? 1 : 0;
  }
  EXPECT_EQ(window.allocations(), 0U);
  EXPECT_GT(free, 0);
}

}  // namespace
}  // namespace ballast::mission

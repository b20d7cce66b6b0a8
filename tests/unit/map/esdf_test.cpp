#include "mission/map/esdf.hpp"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "support/alloc_counter.hpp"
#include "unit/map/map_test_util.hpp"

namespace ballast::map {
namespace {

using test::make_map;

MapConfig small_config(double res) {
  MapConfig c;
  c.bounds_world = {{0.0, 0.0, 0.0}, {12 * res - 1e-6, 10 * res - 1e-6, 8 * res - 1e-6}};
  c.margin_m = 0.0;
  c.resolution_m = res;
  return c;
}

/// Random occupancy: occupied with p_occ, unknown with p_unknown, else free.
void randomize(VoxelMap& m, std::mt19937& rng, double p_occ, double p_unknown) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  m.clear();
  for (VoxelIndex v = 0; v < m.voxel_count(); ++v) {
    const double r = u(rng);
    if (r < p_occ) {
      m.set_log_odds(v, m.clamp_max_log_odds());
    } else if (r >= p_occ + p_unknown) {
      m.set_log_odds(v, m.clamp_min_log_odds());
    }
  }
}

/// Brute force: distance from each voxel centre of `box` to the nearest obstacle centre of `box`.
float brute_force(const VoxelMap& m, const IndexBox& box, const Index3& i, bool unknown_is_occupied) {
  double best = std::numeric_limits<double>::infinity();
  for (std::int32_t z = box.min.z; z < box.max_exclusive.z; ++z) {
    for (std::int32_t y = box.min.y; y < box.max_exclusive.y; ++y) {
      for (std::int32_t x = box.min.x; x < box.max_exclusive.x; ++x) {
        const Occupancy o = m.occupancy(Index3{x, y, z});
        if (o == Occupancy::kOccupied || (unknown_is_occupied && o == Occupancy::kUnknown)) {
          const double dx = x - i.x, dy = y - i.y, dz = z - i.z;
          best = std::min(best, std::sqrt(dx * dx + dy * dy + dz * dz));
        }
      }
    }
  }
  return static_cast<float>(best * m.grid().resolution_m());
}

TEST(Esdf, EqualsBruteForceOnRandomSmallMaps) {
  std::mt19937 rng(5);
  for (double res : {0.05, 0.1}) {
    VoxelMap m = make_map(small_config(res));
    auto esdf = Esdf::create(m.grid(), m.voxel_count());
    ASSERT_TRUE(esdf.ok());
    for (int trial = 0; trial < 6; ++trial) {
      randomize(m, rng, trial < 3 ? 0.02 : 0.1, 0.1);
      for (bool unknown_is_occupied : {false, true}) {
        // The whole map, and a sub-box (obstacles outside it do not count).
        for (const IndexBox& box : {m.grid().full_box(), IndexBox{{2, 1, 1}, {10, 9, 6}}}) {
          ASSERT_TRUE(esdf->compute(m, box, {.unknown_is_occupied = unknown_is_occupied}).ok());
          double max_err = 0.0;
          for (std::int32_t z = box.min.z; z < box.max_exclusive.z; ++z) {
            for (std::int32_t y = box.min.y; y < box.max_exclusive.y; ++y) {
              for (std::int32_t x = box.min.x; x < box.max_exclusive.x; ++x) {
                const float want = brute_force(m, box, {x, y, z}, unknown_is_occupied);
                const float got = esdf->distance_m({x, y, z});
                if (std::isinf(want)) {
                  ASSERT_TRUE(std::isinf(got));
                } else {
                  max_err = std::max(max_err, std::abs(static_cast<double>(got) - static_cast<double>(want)));
                }
              }
            }
          }
          EXPECT_LE(max_err, 1e-6) << "res " << res << " trial " << trial;
        }
      }
    }
  }
}

TEST(Esdf, BoxWithoutObstaclesIsInfiniteAndOutsideTheBoxIsNaN) {
  VoxelMap m = make_map(small_config(0.1));
  for (VoxelIndex v = 0; v < m.voxel_count(); ++v) m.set_log_odds(v, m.clamp_min_log_odds());
  auto esdf = Esdf::create(m.grid(), m.voxel_count());
  ASSERT_TRUE(esdf->compute(m, IndexBox{{0, 0, 0}, {6, 6, 6}}).ok());
  EXPECT_TRUE(std::isinf(esdf->distance_m({2, 2, 2})));
  EXPECT_TRUE(std::isnan(esdf->distance_m({7, 2, 2})));
  EXPECT_EQ(esdf->obstacle_count(), 0U);
  const Esdf::Sample s = esdf->sample({0.25, 0.25, 0.25});
  EXPECT_TRUE(s.valid);
  EXPECT_TRUE(std::isinf(s.distance_m));
  EXPECT_FALSE(esdf->sample({0.95, 0.25, 0.25}).valid);  // beyond the computed box
}

TEST(Esdf, TrilinearSampleAndGradientAtAWall) {
  // A wall at x = 0 (the first voxel column occupied): the field grows linearly with x.
  MapConfig c;
  c.bounds_world = {{0.0, 0.0, 0.0}, {1.99, 1.99, 1.99}};
  c.margin_m = 0.0;
  c.resolution_m = 0.1;
  VoxelMap m = make_map(c);
  for (VoxelIndex v = 0; v < m.voxel_count(); ++v) {
    m.set_log_odds(v, m.grid().unlinear(v).x == 0 ? m.clamp_max_log_odds() : m.clamp_min_log_odds());
  }
  auto esdf = Esdf::create(m.grid(), m.voxel_count());
  ASSERT_TRUE(esdf->compute(m, m.grid().full_box()).ok());
  EXPECT_FLOAT_EQ(esdf->distance_m({7, 3, 3}), 0.7F);
  const Esdf::Sample at_center = esdf->sample({0.75, 0.55, 1.25});
  ASSERT_TRUE(at_center.valid);
  EXPECT_NEAR(at_center.distance_m, 0.7, 1e-6);
  const Esdf::Sample between = esdf->sample({0.78, 1.03, 0.41});
  EXPECT_NEAR(between.distance_m, 0.73, 1e-6);
  EXPECT_NEAR(between.gradient.x(), 1.0, 1e-6);  // points away from the wall, unit slope
  EXPECT_NEAR(between.gradient.y(), 0.0, 1e-6);
  EXPECT_NEAR(between.gradient.z(), 0.0, 1e-6);
}

TEST(Esdf, GradientPointsAwayFromTheNearestSurfaceInAMappedRoom) {
  VoxelMap m = make_map(test::room_config(0.1));
  test::paint_world(m, test::room_world());
  auto esdf = Esdf::create(m.grid(), m.voxel_count());
  ASSERT_TRUE(esdf->compute(m, Aabb{{-0.3, -0.3, -0.3}, {4.3, 4.3, 3.3}}).ok());
  // Near the wall y = 4: nearest surface is +y, so the gradient points −y (GVI yaw = −gradient).
  const Esdf::Sample s = esdf->sample({2.03, 3.42, 1.51});
  ASSERT_TRUE(s.valid);
  EXPECT_NEAR(s.distance_m, 4.05 - 3.42, 0.06);
  EXPECT_LT(s.gradient.y(), -0.9);
  EXPECT_NEAR(s.gradient.x(), 0.0, 0.1);
}

TEST(Esdf, RefusesBoxesBeyondCapacityOrOffTheMap) {
  VoxelMap m = make_map(small_config(0.1));
  auto esdf = Esdf::create(m.grid(), 100);
  ASSERT_TRUE(esdf.ok());
  const Status too_big = esdf->compute(m, m.grid().full_box());
  ASSERT_FALSE(too_big.ok());
  EXPECT_NE(too_big.error().message.find("exceeds the capacity"), std::string::npos);
  EXPECT_FALSE(esdf->compute(m, IndexBox{{50, 50, 50}, {60, 60, 60}}).ok());
  VoxelMap other = make_map(small_config(0.05));
  EXPECT_FALSE(esdf->compute(other, IndexBox{{0, 0, 0}, {2, 2, 2}}).ok());
}

TEST(Esdf, ComputeAndSampleDoNotAllocate) {
  VoxelMap m = make_map(test::room_config(0.1));
  test::paint_world(m, test::room_world());
  auto esdf = Esdf::create(m.grid(), m.voxel_count());
  test::AllocationWindow window;
  ASSERT_TRUE(esdf->compute(m, m.grid().full_box(), {.unknown_is_occupied = true}).ok());
  double sum = 0.0;
  for (int k = 0; k < 100; ++k) sum += esdf->sample({0.5 + 0.03 * k, 2.0, 1.5}).distance_m;
  EXPECT_EQ(window.allocations(), 0U);
  EXPECT_GT(sum, 0.0);
}

}  // namespace
}  // namespace ballast::map

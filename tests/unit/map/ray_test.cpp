#include "mission/map/ray.hpp"

#include <cstdlib>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace ballast::map {
namespace {

std::vector<Index3> walk(const Eigen::Vector3d& from, const Eigen::Vector3d& to, const Index3* clip = nullptr) {
  std::vector<Index3> out;
  walk_grid_ray(make_grid_ray(from, to, clip), [&](const Index3& i) {
    out.push_back(i);
    return true;
  });
  return out;
}

void expect_sequence(const std::vector<Index3>& got, const std::vector<Index3>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t k = 0; k < want.size(); ++k) {
    EXPECT_EQ(got[k], want[k]) << "voxel " << k << ": got (" << got[k].x << "," << got[k].y << "," << got[k].z << ")";
  }
}

TEST(GridRay, AxisAlignedRayVisitsEveryVoxelInOrder) {
  // Along +x from the middle of voxel 1 to the middle of voxel 4.
  expect_sequence(walk({1.5, 0.5, 0.5}, {4.5, 0.5, 0.5}), {{1, 0, 0}, {2, 0, 0}, {3, 0, 0}, {4, 0, 0}});
  // Along −y across two voxels.
  expect_sequence(walk({0.5, 2.2, 7.5}, {0.5, 0.9, 7.5}), {{0, 2, 7}, {0, 1, 7}, {0, 0, 7}});
}

TEST(GridRay, ShallowDiagonalFollowsTheLine) {
  // From (0.5, 0.5) to (3.5, 1.5), slope 1/3: x faces x = 1, 2, 3 are crossed at t = 1/6, 1/2, 5/6 and the
  // y face y = 1 at t = 1/2.
  // The tie at t = 1/2 (the corner (2, 1)) steps y first, as OctoMap does.
  expect_sequence(walk({0.5, 0.5, 0.5}, {3.5, 1.5, 0.5}), {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {2, 1, 0}, {3, 1, 0}});
}

TEST(GridRay, ExactDiagonalThroughCornersBreaksTiesLikeOctomap) {
  // Through the corners (1,1) and (2,2): y is stepped before x at every tie.
  expect_sequence(walk({0.5, 0.5, 0.5}, {2.5, 2.5, 0.5}), {{0, 0, 0}, {0, 1, 0}, {1, 1, 0}, {1, 2, 0}, {2, 2, 0}});
  // Space diagonal through (1,1,1): z first, then y, then x.
  expect_sequence(walk({0.5, 0.5, 0.5}, {1.5, 1.5, 1.5}), {{0, 0, 0}, {0, 0, 1}, {0, 1, 1}, {1, 1, 1}});
}

TEST(GridRay, StartOnAFaceBelongsToTheVoxelAbove) {
  // x = 2.0 exactly lies in voxel 2 (floor). Going +x, the walk starts there.
  expect_sequence(walk({2.0, 0.5, 0.5}, {3.7, 0.5, 0.5}), {{2, 0, 0}, {3, 0, 0}});
  // Going −x from the same face: the start voxel 2 (touched at one face), then 1, then 0.
  expect_sequence(walk({2.0, 0.5, 0.5}, {0.3, 0.5, 0.5}), {{2, 0, 0}, {1, 0, 0}, {0, 0, 0}});
}

TEST(GridRay, ZeroLengthRayVisitsOneVoxel) {
  expect_sequence(walk({3.25, 4.5, 5.75}, {3.25, 4.5, 5.75}), {{3, 4, 5}});
  const GridRay r = make_grid_ray({3.25, 4.5, 5.75}, {3.25, 4.5, 5.75}, nullptr);
  EXPECT_EQ(r.steps, 0);
}

TEST(GridRay, NegativeCoordinatesUseFloor) {
  expect_sequence(walk({0.5, 0.5, 0.5}, {-1.5, 0.5, 0.5}), {{0, 0, 0}, {-1, 0, 0}, {-2, 0, 0}});
}

TEST(GridRay, RandomRaysAreFaceConnectedAndEndAtTheEndVoxel) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-20.0, 20.0);
  for (int trial = 0; trial < 2000; ++trial) {
    const Eigen::Vector3d a(u(rng), u(rng), u(rng));
    const Eigen::Vector3d b(u(rng), u(rng), u(rng));
    const std::vector<Index3> seq = walk(a, b);
    const Index3 first{static_cast<int>(std::floor(a.x())), static_cast<int>(std::floor(a.y())),
                       static_cast<int>(std::floor(a.z()))};
    const Index3 last{static_cast<int>(std::floor(b.x())), static_cast<int>(std::floor(b.y())),
                      static_cast<int>(std::floor(b.z()))};
    ASSERT_EQ(seq.front(), first);
    ASSERT_EQ(seq.back(), last);
    ASSERT_EQ(seq.size(), static_cast<std::size_t>(std::abs(last.x - first.x) + std::abs(last.y - first.y) +
                                                   std::abs(last.z - first.z) + 1));
    for (std::size_t k = 1; k < seq.size(); ++k) {
      const int step =
          std::abs(seq[k].x - seq[k - 1].x) + std::abs(seq[k].y - seq[k - 1].y) + std::abs(seq[k].z - seq[k - 1].z);
      ASSERT_EQ(step, 1) << "trial " << trial;
      // Every visited voxel is pierced by the segment (within rounding): distance from its centre to the line
      // is at most half a space diagonal.
      const Eigen::Vector3d c(seq[k].x + 0.5, seq[k].y + 0.5, seq[k].z + 0.5);
      const Eigen::Vector3d d = (b - a).normalized();
      ASSERT_LE(((c - a) - d * d.dot(c - a)).norm(), 0.8660254 + 1e-9) << "trial " << trial;
    }
  }
}

TEST(GridRay, ClippedRayStaysInsideTheLattice) {
  const Index3 dims{10, 8, 6};
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> inside(0.0, 1.0);
  std::uniform_real_distribution<double> far(-50.0, 50.0);
  for (int trial = 0; trial < 2000; ++trial) {
    const Eigen::Vector3d a(inside(rng) * dims.x, inside(rng) * dims.y, inside(rng) * dims.z);
    const Eigen::Vector3d b(far(rng), far(rng), far(rng));
    const GridRay r = make_grid_ray(a, b, &dims);
    const bool b_inside = b.x() >= 0 && b.y() >= 0 && b.z() >= 0 && b.x() < dims.x && b.y() < dims.y && b.z() < dims.z;
    EXPECT_EQ(r.clipped, !b_inside);
    walk_grid_ray(r, [&](const Index3& i) {
      EXPECT_TRUE(i.x >= 0 && i.y >= 0 && i.z >= 0 && i.x < dims.x && i.y < dims.y && i.z < dims.z)
          << "trial " << trial << " left the lattice at (" << i.x << "," << i.y << "," << i.z << ")";
      return true;
    });
  }
}

TEST(GridRay, VisitorCanStopTheWalk) {
  int visited = 0;
  const std::int32_t n = walk_grid_ray(make_grid_ray({0.5, 0.5, 0.5}, {9.5, 0.5, 0.5}, nullptr), [&](const Index3& i) {
    ++visited;
    return i.x < 3;
  });
  EXPECT_EQ(visited, 4);
  EXPECT_EQ(n, 4);
}

}  // namespace
}  // namespace ballast::map

#include "mission/map/ray.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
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

// ---- rays ending exactly on voxel faces, edges and corners -------------------------------------------------
//
// A walk whose quantised end point lies on a voxel face while it moves down that axis ends in the voxel above the
// face (floor): the segment reaches the face at t = 1 and never crosses it. These tests walk many such rays —
// random, axis-aligned and diagonal, ending on interior faces, edges and corners and on the lattice's own faces
// (where a clipped ray's cut point always lies) — and check every walk against the guarantees of ray.hpp.

std::string describe(const char* kind, int trial, const Eigen::Vector3d& from, const Eigen::Vector3d& to) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%s #%d (%.17g, %.17g, %.17g) -> (%.17g, %.17g, %.17g)", kind, trial, from.x(),
                from.y(), from.z(), to.x(), to.y(), to.z());
  return buf;
}

/// Everything ray.hpp promises about one walk; returns false (with a gtest failure naming `what`) on the first
/// broken promise. Walks both walkers (Index3 and linear indices) and checks they agree.
bool check_walk(const Eigen::Vector3d& from, const Eigen::Vector3d& to, const Index3* clip, const char* kind,
                int trial = 0) {
  const GridRay r = make_grid_ray(from, to, clip);
  std::vector<Index3> seq;
  walk_grid_ray(r, [&](const Index3& i) {
    seq.push_back(i);
    return true;
  });
  auto what = [&] { return describe(kind, trial, from, to); };
  auto name = [&](const Index3& i) {
    return what() + " at voxel (" + std::to_string(i.x) + "," + std::to_string(i.y) + "," + std::to_string(i.z) + ")";
  };
  const Index3 lo{std::min(r.start.x, r.end.x), std::min(r.start.y, r.end.y), std::min(r.start.z, r.end.z)};
  const IndexBox span{
      lo, {std::max(r.start.x, r.end.x) + 1, std::max(r.start.y, r.end.y) + 1, std::max(r.start.z, r.end.z) + 1}};
  EXPECT_EQ(seq.size(), static_cast<std::size_t>(r.steps) + 1) << what();
  if (seq.size() != static_cast<std::size_t>(r.steps) + 1) return false;
  EXPECT_EQ(seq.front(), r.start) << what();
  EXPECT_EQ(seq.back(), r.end) << name(seq.back()) << ": not the end voxel";
  if (!(seq.front() == r.start) || !(seq.back() == r.end)) return false;
  for (std::size_t k = 0; k < seq.size(); ++k) {
    const Index3& i = seq[k];
    if (clip != nullptr && !(i.x >= 0 && i.y >= 0 && i.z >= 0 && i.x < clip->x && i.y < clip->y && i.z < clip->z)) {
      ADD_FAILURE() << name(i) << ": outside the lattice " << clip->x << "×" << clip->y << "×" << clip->z;
      return false;
    }
    if (!span.contains(i)) {
      ADD_FAILURE() << name(i) << ": outside the index box of the end voxels";
      return false;
    }
    if (k > 0 && std::abs(i.x - seq[k - 1].x) + std::abs(i.y - seq[k - 1].y) + std::abs(i.z - seq[k - 1].z) != 1) {
      ADD_FAILURE() << name(i) << ": not a face neighbour of the previous voxel";
      return false;
    }
  }
  if (clip == nullptr) {
    const Index3 want{static_cast<int>(std::floor(to.x())), static_cast<int>(std::floor(to.y())),
                      static_cast<int>(std::floor(to.z()))};
    EXPECT_EQ(r.end, want) << what() << ": the end voxel is not floor(to)";
    if (!(r.end == want)) return false;
  }
  // The branch-free linear walker visits the same voxels.
  const std::int64_t sy = 1000;
  const std::int64_t sz = 1000 * 1000;
  std::size_t k = 0;
  bool same = true;
  walk_linear_ray<true>(r, sy, sz, [&](std::int64_t idx, const std::int32_t cur[3]) {
    same = same && k < seq.size() && cur[0] == seq[k].x && cur[1] == seq[k].y && cur[2] == seq[k].z &&
           idx == seq[k].x + sy * seq[k].y + sz * seq[k].z;
    ++k;
    return same;
  });
  EXPECT_TRUE(same && k == seq.size()) << what() << ": the linear walk differs";
  return same && k == seq.size();
}

TEST(GridRay, ClippedRayCutOnAVoxelEdgeStaysInsideTheLattice) {
  // The reported case: the sim18 map's lattice at 0.05 m (x from −1.0 m, z from −1.0 m: origin keys −20, 101
  // voxels in z), the sensor at (2.7888588922833066, 1.5703231127849673, 2.0611415346340505) m and a 5 m ray
  // (cos 45°, 0, −sin 45°). It leaves the lattice through its floor (z = 0) where x is 137.0000085 voxels: the cut
  // point quantises to the x face 137, so x and the clipped z both cross a face at t = 1; the tie-break (z first)
  // used to take z's crossing of the lattice floor and step to z = −1.
  const Index3 dims{521, 21, 101};
  const double r = 0.05;
  const Eigen::Vector3d sensor_m(2.7888588922833066, 1.5703231127849673, 2.0611415346340505);
  const Eigen::Vector3d from = sensor_m / r + Eigen::Vector3d(20.0, -20.0, 20.0);
  const double c = std::cos(M_PI / 4.0) * 5.0 / r;
  const Eigen::Vector3d to = from + Eigen::Vector3d(c, 0.0, -c);
  const GridRay ray = make_grid_ray(from, to, &dims);
  EXPECT_TRUE(ray.clipped);
  EXPECT_EQ(ray.end, (Index3{137, 11, 0}));
  EXPECT_TRUE(check_walk(from, to, &dims, "sim18 45° ray"));
}

TEST(GridRay, UnclippedRayEndingOnAFaceGoingDownStaysInItsEndBox) {
  // The same tie without clipping: from (0.5, 0.5, 2.5) to (2, 0.5, 1). x reaches face 2 (entering voxel 2) and z
  // reaches face 1 (staying in voxel 1) at t = 1: only x's crossing is real. The old walk took z there and ended at
  // (1, 0, 0), outside the box of its end voxels and not at its end voxel.
  EXPECT_TRUE(check_walk({0.5, 0.5, 2.5}, {2.0, 0.5, 1.0}, nullptr, "45° ray onto an edge"));
  // An axis that ends that way loses ties with the other axes (its end point is taken an infinitesimal above the
  // face): at the corner t = 1/3 x steps before z.
  expect_sequence(walk({0.5, 0.5, 2.5}, {2.0, 0.5, 1.0}), {{0, 0, 2}, {1, 0, 2}, {1, 0, 1}, {2, 0, 1}});
  // Ties between axes that both end that way, or neither, keep OctoMap's order (y before x).
  expect_sequence(walk({0.5, 0.5, 0.5}, {2.0, 2.0, 0.5}), {{0, 0, 0}, {0, 1, 0}, {1, 1, 0}, {1, 2, 0}, {2, 2, 0}});
  expect_sequence(walk({2.5, 2.5, 0.5}, {1.0, 1.0, 0.5}), {{2, 2, 0}, {2, 1, 0}, {1, 1, 0}});
}

TEST(GridRay, RandomRaysEndingOnFacesEdgesAndCornersKeepEveryGuarantee) {
  const Index3 dims{9, 7, 8};
  const double n[3] = {9.0, 7.0, 8.0};
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::uniform_int_distribution<int> pick(0, 5);
  // One coordinate of a point on the lattice's faces, edges and corners, or inside it: a lattice face (0 or n),
  // an interior voxel face, a hair above a face (it quantises onto the face: 2^-16 ≈ 1.5e-5) or anywhere.
  auto coord = [&](int k, bool on_boundary) {
    if (on_boundary) return u01(rng) < 0.5 ? 0.0 : n[k];
    switch (pick(rng)) {
      case 0:
      case 1:
        return std::floor(u01(rng) * (n[k] + 1.0));
      case 2:
        return std::floor(u01(rng) * n[k]) + 1e-7;
      default:
        return u01(rng) * n[k];
    }
  };
  auto origin = [&]() {
    Eigen::Vector3d o;
    for (int k = 0; k < 3; ++k) {
      const int c = pick(rng);
      o[k] = c == 0 ? std::floor(u01(rng) * n[k]) : (c == 1 ? std::floor(u01(rng) * n[k]) + 0.5 : u01(rng) * n[k]);
    }
    return o;
  };
  int checked = 0;
  for (int trial = 0; trial < 10000; ++trial) {
    const Eigen::Vector3d from = origin();
    // An exit point on the lattice boundary: one, two or three coordinates on a lattice face (a face, an edge,
    // a corner), the others on voxel faces or anywhere.
    Eigen::Vector3d exit;
    const int boundary_axis = trial % 3;
    const int boundary_axes = 1 + (trial / 3) % 3;
    for (int k = 0; k < 3; ++k) exit[k] = coord(k, (k - boundary_axis + 3) % 3 < boundary_axes);
    if ((exit - from).squaredNorm() < 1e-12) continue;
    // Ending exactly on the boundary, or beyond it (clipped); walked clipped and unclipped.
    for (const double s : {1.0, 1.0 + u01(rng) * 3.0}) {
      const Eigen::Vector3d to = from + s * (exit - from);
      if (!check_walk(from, to, &dims, "clipped", trial)) return;
      if (!check_walk(from, to, nullptr, "unclipped", trial)) return;
      ++checked;
    }
    // And ending on an interior face, edge or corner.
    Eigen::Vector3d inner;
    for (int k = 0; k < 3; ++k) inner[k] = coord(k, false);
    if (!check_walk(from, inner, &dims, "inner clipped", trial)) return;
    if (!check_walk(from, inner, nullptr, "inner unclipped", trial)) return;
    ++checked;
  }
  EXPECT_GT(checked, 25000);
}

TEST(GridRay, AxisAndDiagonalRaysToTheLatticeBoundaryKeepEveryGuarantee) {
  // From voxel centres, faces, edges and corners along all 26 axis and diagonal directions, ending exactly on the
  // lattice boundary and beyond it.
  const Index3 dims{6, 5, 7};
  const double n[3] = {6.0, 5.0, 7.0};
  int checked = 0;
  for (int ox = 0; ox <= 12; ++ox) {
    for (int oy = 0; oy <= 10; ++oy) {
      for (int oz = 0; oz <= 14; ++oz) {
        const Eigen::Vector3d from(0.5 * ox, 0.5 * oy, 0.5 * oz);
        if (from.x() >= n[0] || from.y() >= n[1] || from.z() >= n[2]) continue;  // origins inside [0, n)
        for (int dir = 0; dir < 27; ++dir) {
          const Eigen::Vector3d d(dir % 3 - 1, (dir / 3) % 3 - 1, dir / 9 - 1);
          if (d.isZero()) continue;
          double t_exit = 1e9;  // parameter where the ray meets the lattice boundary
          for (int k = 0; k < 3; ++k) {
            if (d[k] > 0) t_exit = std::min(t_exit, (n[k] - from[k]) / d[k]);
            if (d[k] < 0) t_exit = std::min(t_exit, -from[k] / d[k]);
          }
          for (const double s : {t_exit, t_exit + 0.5, t_exit + 3.0, 0.5 * t_exit}) {
            const Eigen::Vector3d to = from + s * d;
            if (!check_walk(from, to, &dims, "aligned", dir) || !check_walk(from, to, nullptr, "aligned", dir)) return;
            ++checked;
          }
        }
      }
    }
  }
  EXPECT_GT(checked, 20000);
}

}  // namespace
}  // namespace ballast::map

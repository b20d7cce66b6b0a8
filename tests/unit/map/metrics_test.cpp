#include "mission/map/metrics.hpp"

#include <gtest/gtest.h>

#include "unit/map/map_test_util.hpp"

namespace ballast::map {
namespace {

using test::make_map;

/// A free cube of 10 × 10 × 10 voxels (1 m at 0.1 m) inside a solid occupied block; beyond: unknown.
VoxelMap cube_map() {
  MapConfig c;
  c.bounds_world = {{0.0, 0.0, 0.0}, {1.99, 1.99, 1.99}};
  c.margin_m = 0.0;
  c.resolution_m = 0.1;
  VoxelMap m = make_map(c);
  for (VoxelIndex v = 0; v < m.voxel_count(); ++v) {
    const Index3 i = m.grid().unlinear(v);
    const bool in_cube = i.x >= 5 && i.x < 15 && i.y >= 5 && i.y < 15 && i.z >= 5 && i.z < 15;
    const bool in_shell = i.x >= 3 && i.x < 17 && i.y >= 3 && i.y < 17 && i.z >= 3 && i.z < 17;
    if (in_cube) {
      m.set_log_odds(v, m.clamp_min_log_odds());
    } else if (in_shell) {
      m.set_log_odds(v, m.clamp_max_log_odds());
    }
  }
  return m;
}

TEST(SurfaceMetrics, MappedSurfaceIsTheFacesTowardsFreeSpace) {
  const VoxelMap m = cube_map();
  const SurfaceMetrics s = compute_surface_metrics(m, 1.5);
  EXPECT_EQ(s.free_voxels, 1000U);
  EXPECT_EQ(s.occupied_voxels, 14U * 14 * 14 - 1000);
  EXPECT_NEAR(s.known_volume_m3, 14 * 14 * 14 * 1e-3, 1e-9);
  // The six inner faces of a 1 m cube: 6 m², carried by 600 faces on 600 voxels.
  EXPECT_EQ(s.surface_faces, 600U);
  EXPECT_EQ(s.surface_voxels, 600U);
  EXPECT_NEAR(s.mapped_surface_m2, 6.0, 1e-9);
  EXPECT_EQ(s.inspected_faces, 0U);
  EXPECT_EQ(s.coverage_ratio, 0.0);
}

TEST(SurfaceMetrics, CoverageCountsOnlyFacesSeenWithinDeltaMaxAndRespectsTheFilter) {
  VoxelMap m = cube_map();
  // See the floor of the cube (z index 4) from 1 m, the ceiling (z index 15) from 2 m.
  for (VoxelIndex v = 0; v < m.voxel_count(); ++v) {
    const Index3 i = m.grid().unlinear(v);
    if (i.x < 5 || i.x >= 15 || i.y < 5 || i.y >= 15) continue;
    if (i.z == 4) m.mark_seen(v, 1.0);
    if (i.z == 15) m.mark_seen(v, 2.0);
  }
  const SurfaceMetrics s = compute_surface_metrics(m, 1.5);
  EXPECT_EQ(s.inspected_faces, 100U);
  EXPECT_NEAR(s.inspected_surface_m2, 1.0, 1e-9);
  EXPECT_NEAR(s.coverage_ratio, 1.0 / 6.0, 1e-12);
  EXPECT_NEAR(compute_surface_metrics(m, 2.5).coverage_ratio, 2.0 / 6.0, 1e-12);
  // V_C without the floor band: 5 faces remain, of which the seen ceiling is farther than 1.5 m.
  SurfaceFilter no_floor;
  ASSERT_TRUE(no_floor.exclude_z_band(-1.0, 0.5));
  const SurfaceMetrics f = compute_surface_metrics(m, 1.5, no_floor);
  EXPECT_NEAR(f.mapped_surface_m2, 5.0, 1e-9);
  EXPECT_EQ(f.inspected_faces, 0U);
  EXPECT_NEAR(compute_surface_metrics(m, 2.5, no_floor).coverage_ratio, 1.0 / 5.0, 1e-12);
}

TEST(SurfaceMetrics, ASurfaceSeenOnAVoxelTheLidarClearedLaterStaysInspected) {
  // The layer over the cube's floor plate (z index 5, x < 10) is seen from above as the surface and then cleared by
  // the LiDAR: the camera's mark stays on the freed voxels, the plate voxels behind them were never seen
  // themselves. A plate face counts through a freed voxel seen within δ_max looking down at it (through its top
  // face, +z: face 5); not through one seen from beyond δ_max, nor the walls' faces beside the freed voxels (the
  // camera did not look at them through those voxels).
  VoxelMap m = cube_map();
  for (VoxelIndex v = 0; v < m.voxel_count(); ++v) {
    const Index3 i = m.grid().unlinear(v);
    if (i.x < 5 || i.x >= 10 || i.y < 5 || i.y >= 15 || i.z != 5) continue;  // 50 voxels
    m.set_log_odds(v, m.clamp_max_log_odds());                               // occupied: the camera sees them
    m.mark_seen(v, i.y < 10 ? 1.0 : 2.0);                                    // 25 within δ_max 1.5, 25 beyond
    m.mark_face_seen(v, 5);                                                  // entered moving down, through the +z face
    m.set_log_odds(v, m.clamp_min_log_odds());                               // then the LiDAR clears them
  }
  const SurfaceMetrics s = compute_surface_metrics(m, 1.5);
  EXPECT_EQ(s.surface_faces, 600U);      // the same cube
  EXPECT_EQ(s.inspected_faces, 25U);     // the plate faces under the 25 seen within δ_max
  EXPECT_EQ(s.inspected_faces_own, 0U);  // no surface voxel was seen itself
  EXPECT_NEAR(s.coverage_ratio, 25.0 / 600.0, 1e-12);
  EXPECT_EQ(s.coverage_ratio_own, 0.0);
  EXPECT_EQ(compute_surface_metrics(m, 2.5).inspected_faces, 50U);
  EXPECT_EQ(surface_view_distance_mm(m, Index3{6, 6, 4}), 1000U);
  EXPECT_EQ(surface_view_distance_mm(m, Index3{4, 6, 5}), VoxelMap::kUnseenMm);  // the wall beside a freed voxel
  // Seen through a face that does not look at the plate (a ray going up, through the −z face): no plate face.
  VoxelMap up = cube_map();
  const VoxelIndex f = up.grid().linear(Index3{7, 7, 5});
  up.set_log_odds(f, up.clamp_max_log_odds());
  up.mark_seen(f, 1.0);
  up.mark_face_seen(f, 4);
  up.set_log_odds(f, up.clamp_min_log_odds());
  EXPECT_EQ(compute_surface_metrics(up, 1.5).inspected_faces, 0U);
  // A surface voxel seen itself counts all its faces once, whatever is in front of them.
  m.mark_seen(m.grid().linear(Index3{5, 5, 4}), 0.5);
  const SurfaceMetrics t = compute_surface_metrics(m, 1.5);
  EXPECT_EQ(t.inspected_faces, 25U);  // its one face was counted through the voxel in front already
  EXPECT_EQ(t.inspected_faces_own, 1U);
}

TEST(SurfaceMetrics, PointDensityIsReturnsPerSquareMetreOfMappedSurface) {
  VoxelMap m = cube_map();
  // 50 returns into one floor voxel of the cube, from the cube's centre.
  const Pose sensor = Pose::from_position_yaw({1.0, 1.0, 1.0}, 0.0);
  const std::vector<Eigen::Vector3f> pts(50, Eigen::Vector3f(0.03F, 0.04F, -0.55F));
  ASSERT_TRUE(m.integrate_points(pts, sensor, 0).ok());
  const SurfaceMetrics s = compute_surface_metrics(m, 1.5);
  EXPECT_EQ(s.surface_points, 50U);
  EXPECT_NEAR(s.points_per_m2, 50.0 / 6.0, 1e-9);
  // A region: only the voxels in it count.
  const IndexBox lower_half{{0, 0, 0}, {20, 20, 10}};
  const SurfaceMetrics h = compute_surface_metrics(m, 1.5, {}, &lower_half);
  EXPECT_EQ(h.surface_points, 50U);
  EXPECT_LT(h.mapped_surface_m2, s.mapped_surface_m2);
}

}  // namespace
}  // namespace ballast::map

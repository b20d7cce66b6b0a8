// Camera coverage and VisualGain (queries.hpp).
#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "mission/map/queries.hpp"
#include "support/alloc_counter.hpp"
#include "unit/map/map_test_util.hpp"

namespace ballast::map {
namespace {

using test::make_map;
using test::paint_world;
using test::room_config;
using test::room_world;

CameraRays camera(double max_range_m = 5.0, bool unknown_occludes = true) {
  CameraModel m;
  m.max_range_m = max_range_m;
  m.unknown_occludes = unknown_occludes;
  auto r = CameraRays::create(m);
  EXPECT_TRUE(r.ok());
  return std::move(r).value();
}

VoxelIndex voxel_at(const VoxelMap& m, const Eigen::Vector3d& p) {
  Index3 i;
  EXPECT_TRUE(m.grid().index_of(p, &i)) << p.transpose();
  return m.grid().linear(i);
}

TEST(CameraRays, SamplesThePixelGridWithinTheFieldOfView) {
  const CameraRays rays = camera();
  EXPECT_EQ(rays.directions_camera().size(), 90U * 68U);  // ceil(720/8) × ceil(540/8)
  double max_az = 0.0;
  double max_el = 0.0;
  for (const auto& d : rays.directions_camera()) {
    EXPECT_NEAR(d.norm(), 1.0F, 1e-6F);
    ASSERT_GT(d.x(), 0.0F);
    max_az = std::max(max_az, std::abs(std::atan2(static_cast<double>(d.y()), static_cast<double>(d.x()))));
    max_el = std::max(max_el, std::abs(std::atan2(static_cast<double>(d.z()), static_cast<double>(d.x()))));
  }
  EXPECT_LE(max_az, 0.5 * 85.0 * M_PI / 180.0);
  EXPECT_GT(max_az, 0.95 * 0.5 * 85.0 * M_PI / 180.0);
  EXPECT_LE(max_el, 0.5 * 64.0 * M_PI / 180.0);
  CameraModel bad;
  bad.pixel_step_px = 0;
  ASSERT_FALSE(CameraRays::create(bad).ok());
  EXPECT_NE(CameraRays::create(bad).error().message.find("camera.pixel_step_px"), std::string::npos);
}

TEST(CameraCoverage, MarksTheWallInFrontWithItsViewingDistance) {
  VoxelMap m = make_map(room_config(0.1));
  paint_world(m, room_world());
  const CameraRays rays = camera();
  const Pose cam = Pose::from_position_yaw({1.0, 2.0, 1.5}, 0.0);  // facing +x, the wall x = 4
  const CoverageStats st = update_camera_coverage(m, rays, cam);
  EXPECT_EQ(st.rays, rays.directions_camera().size());
  EXPECT_GT(st.voxels_hit, 0U);
  const VoxelIndex ahead = voxel_at(m, {4.05, 2.05, 1.55});
  EXPECT_TRUE(std::isfinite(m.view_distance_m(ahead)));
  EXPECT_NEAR(m.view_distance_m(ahead), (Eigen::Vector3d(4.05, 2.05, 1.55) - cam.position).norm(), 0.0006);
  // Only the first occupied voxel of a ray is seen, not the one behind it, nor the wall behind the camera.
  EXPECT_EQ(m.view_distance_mm(voxel_at(m, {4.15, 2.05, 1.55})), VoxelMap::kUnseenMm);
  EXPECT_EQ(m.view_distance_mm(voxel_at(m, {-0.05, 2.05, 1.55})), VoxelMap::kUnseenMm);
  // Free voxels are never marked.
  EXPECT_EQ(m.view_distance_mm(voxel_at(m, {3.95, 2.05, 1.55})), VoxelMap::kUnseenMm);
}

TEST(CameraCoverage, PillarHidesTheWallBehindIt) {
  test::map_scene::BoxWorld world = room_world();
  world.obstacles.push_back({{2.0, 1.8, 0.0}, {2.4, 2.2, 3.0}});
  VoxelMap m = make_map(room_config(0.1));
  paint_world(m, world);
  const Pose cam = Pose::from_position_yaw({1.0, 2.0, 1.5}, 0.0);
  update_camera_coverage(m, camera(), cam);
  EXPECT_NE(m.view_distance_mm(voxel_at(m, {2.05, 2.05, 1.55})), VoxelMap::kUnseenMm);  // pillar face
  for (double y : {1.85, 1.95, 2.05, 2.15}) {  // the wall in the pillar's shadow
    EXPECT_EQ(m.view_distance_mm(voxel_at(m, {4.05, y, 1.55})), VoxelMap::kUnseenMm) << y;
  }
  EXPECT_NE(m.view_distance_mm(voxel_at(m, {4.05, 3.25, 1.55})), VoxelMap::kUnseenMm);  // beside the shadow
}

TEST(CameraCoverage, KeepsTheMinimumViewingDistance) {
  VoxelMap m = make_map(room_config(0.1));
  paint_world(m, room_world());
  const CameraRays rays = camera();
  const VoxelIndex target = voxel_at(m, {4.05, 2.05, 1.55});
  update_camera_coverage(m, rays, Pose::from_position_yaw({1.0, 2.0, 1.5}, 0.0));
  const std::uint16_t far_mm = m.view_distance_mm(target);
  update_camera_coverage(m, rays, Pose::from_position_yaw({3.0, 2.0, 1.5}, 0.0));
  const std::uint16_t near_mm = m.view_distance_mm(target);
  EXPECT_LT(near_mm, far_mm);
  EXPECT_NEAR(near_mm, 1000.0 * (Eigen::Vector3d(4.05, 2.05, 1.55) - Eigen::Vector3d(3.0, 2.0, 1.5)).norm(), 1.0);
  update_camera_coverage(m, rays, Pose::from_position_yaw({1.0, 2.0, 1.5}, 0.0));
  EXPECT_EQ(m.view_distance_mm(target), near_mm);
  m.clear_coverage();
  EXPECT_EQ(m.view_distance_mm(target), VoxelMap::kUnseenMm);
  EXPECT_EQ(m.state_bytes()[target] & VoxelMap::kStateSeen, 0);
}

TEST(CameraCoverage, UnknownVoxelsOccludeOnlyWhenTheModelSaysSo) {
  VoxelMap m = make_map(room_config(0.1));
  paint_world(m, room_world());
  VoxelMap holey = make_map(room_config(0.1));
  for (VoxelIndex v = 0; v < m.voxel_count(); ++v) {
    const Eigen::Vector3d c = m.grid().center_of(v);
    if (std::abs(c.x() - 2.55) > 0.01) holey.set_log_odds(v, m.log_odds(v));  // a slab at x = 2.55 m stays unknown
  }
  const Pose cam = Pose::from_position_yaw({1.0, 2.0, 1.5}, 0.0);
  const VoxelIndex target = voxel_at(m, {4.05, 2.05, 1.55});
  VoxelMap a = make_map(room_config(0.1));
  ASSERT_TRUE(a.copy_from(holey).ok());
  update_camera_coverage(a, camera(5.0, true), cam);
  EXPECT_EQ(a.view_distance_mm(target), VoxelMap::kUnseenMm);
  update_camera_coverage(holey, camera(5.0, false), cam);
  EXPECT_NE(holey.view_distance_mm(target), VoxelMap::kUnseenMm);
}

TEST(VisualGain, CountsUnseenSurfaceWithinDeltaMaxOnly) {
  VoxelMap m = make_map(room_config(0.05));
  paint_world(m, room_world());
  const CameraRays rays = camera();
  VoxelSet gain(m.voxel_count(), 100'000);
  const SurfaceFilter all;
  const double delta_max = 1.5;
  const Pose cam = Pose::from_position_yaw({3.0, 2.0, 1.5}, 0.0);  // 1 m from the wall x = 4
  const std::size_t n = visual_gain(m, rays, cam, delta_max, all, gain);
  ASSERT_GT(n, 100U);
  std::set<VoxelIndex> unique(gain.indices().begin(), gain.indices().end());
  EXPECT_EQ(unique.size(), n);
  for (VoxelIndex v : gain.indices()) {
    ASSERT_EQ(m.occupancy(v), Occupancy::kOccupied);
    ASSERT_LE((m.grid().center_of(v) - cam.position).norm(), delta_max + 1e-9);
    ASSERT_GE(m.grid().center_of(v).x(), 4.0);  // the wall in front (floor and ceiling are beyond δ_max)
  }
  // What the camera has seen from here within δ_max no longer counts.
  update_camera_coverage(m, rays, cam);
  EXPECT_EQ(visual_gain(m, rays, cam, delta_max, all, gain), 0U);
  // From 3 m away the wall is beyond δ_max: no gain, although the camera sees it.
  VoxelMap far_map = make_map(room_config(0.05));
  paint_world(far_map, room_world());
  EXPECT_EQ(visual_gain(far_map, rays, Pose::from_position_yaw({1.0, 2.0, 1.5}, 0.0), delta_max, all, gain), 0U);
}

TEST(VisualGain, TheSurfaceRuleCountsAVoxelSeenThroughTheFreedVoxelInFrontAsSeen) {
  // The wall's front layer (x 4.00–4.05) is seen from 1 m, then cleared by the LiDAR (a plate on a voxel boundary):
  // the layer behind it is the surface now, never seen by its own mark.
  const auto seen_then_cleared = [](const Pose& seen_from) {
    VoxelMap m = make_map(room_config(0.05));
    paint_world(m, room_world());
    const CameraRays rays = camera();
    VoxelSet front(m.voxel_count(), 100'000);
    visual_gain(m, rays, Pose::from_position_yaw({3.0, 2.0, 1.5}, 0.0), 1.5, {}, front);
    update_camera_coverage(m, rays, seen_from);
    for (const VoxelIndex v : front.indices()) m.set_log_odds(v, m.clamp_min_log_odds());
    return std::pair{std::move(m), front.size()};
  };
  const CameraRays rays = camera();
  const Pose near = Pose::from_position_yaw({3.0, 2.0, 1.5}, 0.0);
  const auto [m, front] = seen_then_cleared(near);
  ASSERT_GT(front, 100U);
  VoxelSet gain(m.voxel_count(), 100'000);
  // By its own mark the layer behind is unseen: the same camera would fly there again for it.
  const std::size_t own = visual_gain(m, rays, near, 1.5, {}, gain, SeenRule::kOwnMark);
  EXPECT_GT(own, front / 2);
  std::size_t behind = 0;
  for (const VoxelIndex v : gain.indices()) behind += m.grid().center_of(v).x() >= 4.05 ? 1U : 0U;
  EXPECT_GE(behind, own * 9 / 10) << own;
  // As λ_C counts it, it was seen where the freed voxel in front was seen within δ_max looking towards it (a ray
  // that entered it through its −x face; a grazing ray that came in through a side face was not looking at the
  // layer behind).
  const std::size_t surface = visual_gain(m, rays, near, 1.5, {}, gain, SeenRule::kSurface);
  EXPECT_LT(surface, own / 5) << own;
  // Seen from 3 m, beyond δ_max: the front's mark does not count for the layer behind either.
  const auto [far_map, far_front] = seen_then_cleared(Pose::from_position_yaw({1.0, 2.0, 1.5}, 0.0));
  EXPECT_EQ(far_front, front);
  EXPECT_EQ(visual_gain(far_map, rays, near, 1.5, {}, gain, SeenRule::kSurface),
            visual_gain(far_map, rays, near, 1.5, {}, gain, SeenRule::kOwnMark));
  EXPECT_GT(visual_gain(far_map, rays, near, 1.5, {}, gain, SeenRule::kSurface), front / 2);
}

TEST(VisualGain, SeenOnlyFromFartherThanDeltaMaxStillCounts) {
  VoxelMap m = make_map(room_config(0.05));
  paint_world(m, room_world());
  const CameraRays rays = camera();
  VoxelSet gain(m.voxel_count(), 100'000);
  const Pose near = Pose::from_position_yaw({3.0, 2.0, 1.5}, 0.0);
  const std::size_t before = visual_gain(m, rays, near, 1.5, {}, gain);
  update_camera_coverage(m, rays, Pose::from_position_yaw({1.0, 2.0, 1.5}, 0.0));  // seen from ~3 m
  EXPECT_EQ(visual_gain(m, rays, near, 1.5, {}, gain), before);
}

TEST(VisualGain, AVoxelSeenFromOneSideStillCountsItsOtherFace) {
  // A plate one voxel thick across the room at x = 2.0–2.1 (a web inside a voxel): a camera on its −x side
  // marks the voxels' −x faces only; from the +x side the faces there still count, per face, not per voxel.
  test::map_scene::BoxWorld world = room_world();
  world.obstacles.push_back({{2.0, 1.0, 0.0}, {2.1, 3.0, 3.0}});
  VoxelMap m = make_map(room_config(0.1));
  paint_world(m, world);
  const CameraRays rays = camera();
  const VoxelIndex plate = voxel_at(m, {2.05, 2.05, 1.55});
  const Pose west = Pose::from_position_yaw({1.2, 2.0, 1.5}, 0.0);   // facing +x
  const Pose east = Pose::from_position_yaw({2.9, 2.0, 1.5}, M_PI);  // facing −x
  VoxelSet faces(m.voxel_count() * VoxelMap::kFaces, 100'000);
  VoxelSet voxels(m.voxel_count(), 100'000);
  ASSERT_GT(visual_gain_faces(m, rays, west, 1.5, {}, faces), 0U);
  EXPECT_TRUE(faces.contains(plate * VoxelMap::kFaces + 0));  // entered moving +x: the −x face
  EXPECT_FALSE(faces.contains(plate * VoxelMap::kFaces + 1));
  update_camera_coverage(m, rays, west);
  EXPECT_EQ(m.seen_faces(plate), 1U << 0);
  EXPECT_FALSE(faces.contains(plate * VoxelMap::kFaces + 1));
  // Per voxel the plate is done; per face its +x side is not.
  visual_gain(m, rays, east, 1.5, {}, voxels);
  EXPECT_FALSE(voxels.contains(plate));
  visual_gain_faces(m, rays, east, 1.5, {}, faces);
  EXPECT_TRUE(faces.contains(plate * VoxelMap::kFaces + 1));
  EXPECT_FALSE(faces.contains(plate * VoxelMap::kFaces + 0));
  update_camera_coverage(m, rays, east);
  EXPECT_EQ(m.seen_faces(plate), (1U << 0) | (1U << 1));
  visual_gain_faces(m, rays, east, 1.5, {}, faces);
  EXPECT_FALSE(faces.contains(plate * VoxelMap::kFaces + 1));
  // The side range bounds what is marked per face; clear_coverage clears the faces too.
  m.clear_coverage();
  EXPECT_EQ(m.seen_faces(plate), 0U);
  CameraModel short_sides;
  short_sides.side_range_m = 0.5;  // the plate is 0.85 m from the west camera
  update_camera_coverage(m, CameraRays::create(short_sides).value(), west);
  EXPECT_NE(m.view_distance_mm(plate), VoxelMap::kUnseenMm);
  EXPECT_EQ(m.seen_faces(plate), 0U);
}

TEST(VisualGain, RespectsTheSurfaceFilter) {
  VoxelMap m = make_map(room_config(0.05));
  paint_world(m, room_world());
  const CameraRays rays = camera();
  VoxelSet gain(m.voxel_count(), 100'000);
  // Looking down at the floor from 0.8 m: everything it sees is floor.
  Pose cam;
  cam.position = {2.0, 2.0, 0.8};
  cam.orientation = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY());  // x forward → −z
  const std::size_t all = visual_gain(m, rays, cam, 1.5, {}, gain);
  ASSERT_GT(all, 100U);
  SurfaceFilter no_floor;
  ASSERT_TRUE(no_floor.exclude_z_band(-1.0, 0.05));
  EXPECT_EQ(visual_gain(m, rays, cam, 1.5, no_floor, gain), 0U);
  SurfaceFilter one_patch;
  ASSERT_TRUE(one_patch.include({{1.8, 1.8, -1.0}, {2.2, 2.2, 0.1}}));
  const std::size_t patch = visual_gain(m, rays, cam, 1.5, one_patch, gain);
  EXPECT_GT(patch, 0U);
  EXPECT_LT(patch, all);
  for (VoxelIndex v : gain.indices()) ASSERT_TRUE(one_patch.accepts(m.grid().center_of(v)));
}

TEST(VisualGain, AnExcludedFloorKeepsTheStructureStandingOnIt) {
  // A floor web 0.3 m tall, one voxel thick, across the room at x = 1.9–2.0. V_C is everything but the floor
  // band (z ≤ 0.15 m); with keep_risers the web's voxels inside the band (something occupied above them) count,
  // the floor plate's (free above) do not.
  test::map_scene::BoxWorld world = room_world();
  world.obstacles.push_back({{1.9, 1.0, 0.0}, {2.0, 3.0, 0.3}});
  VoxelMap m = make_map(room_config(0.1));
  paint_world(m, world);
  const CameraRays rays = camera();
  Pose cam;
  cam.position = {1.2, 2.0, 0.8};
  cam.orientation = Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitY());  // looking +x, 45° down
  SurfaceFilter band;
  ASSERT_TRUE(band.exclude_z_band(-10.0, 0.15));
  SurfaceFilter risers = band;
  risers.keep_risers(true);
  const VoxelIndex web_root = voxel_at(m, {1.95, 2.05, 0.05});
  const VoxelIndex floor_plate = voxel_at(m, {1.55, 2.05, -0.05});
  ASSERT_EQ(m.occupancy(web_root), Occupancy::kOccupied);
  ASSERT_EQ(m.occupancy(floor_plate), Occupancy::kOccupied);
  VoxelSet all(m.voxel_count(), 100'000);
  visual_gain(m, rays, cam, 1.5, {}, all);
  ASSERT_TRUE(all.contains(web_root));
  ASSERT_TRUE(all.contains(floor_plate));
  VoxelSet gain(m.voxel_count(), 100'000);
  visual_gain(m, rays, cam, 1.5, band, gain);
  EXPECT_FALSE(gain.contains(web_root));
  EXPECT_FALSE(gain.contains(floor_plate));
  visual_gain(m, rays, cam, 1.5, risers, gain);
  EXPECT_TRUE(gain.contains(web_root));
  EXPECT_FALSE(gain.contains(floor_plate));
  VoxelSet faces(m.voxel_count() * VoxelMap::kFaces, 100'000);
  visual_gain_faces(m, rays, cam, 1.5, risers, faces);
  EXPECT_TRUE(faces.contains(web_root * VoxelMap::kFaces + 0));  // its −x face, towards the camera
  for (std::uint32_t f = 0; f < VoxelMap::kFaces; ++f) EXPECT_FALSE(faces.contains(floor_plate * VoxelMap::kFaces + f));
}

TEST(VisualGain, QueriesDoNotAllocate) {
  VoxelMap m = make_map(room_config(0.05));
  paint_world(m, room_world());
  const CameraRays rays = camera();
  VoxelSet gain(m.voxel_count(), 100'000);
  SurfaceFilter filter;
  filter.exclude_z_band(-1.0, 0.05);
  test::AllocationWindow window;
  std::size_t total = 0;
  for (int k = 0; k < 20; ++k) {
    total += visual_gain(m, rays, Pose::from_position_yaw({3.0, 3.0, 1.5}, 0.3 * k), 1.5, filter, gain);
  }
  update_camera_coverage(m, rays, Pose::from_position_yaw({2.5, 2.0, 1.5}, 0.0));
  EXPECT_EQ(window.allocations(), 0U);
  EXPECT_GT(total, 0U);
}

TEST(VoxelSet, ClearRemovesOnlyItsMembersAndOverflowIsReported) {
  VoxelSet s(1000, 3);
  EXPECT_TRUE(s.insert(5));
  EXPECT_FALSE(s.insert(5));
  EXPECT_TRUE(s.insert(999));
  EXPECT_TRUE(s.insert(64));
  EXPECT_FALSE(s.insert(7));
  EXPECT_TRUE(s.overflowed());
  EXPECT_FALSE(s.contains(7));
  EXPECT_EQ(s.size(), 3U);
  s.clear();
  EXPECT_EQ(s.size(), 0U);
  EXPECT_FALSE(s.contains(5));
  EXPECT_FALSE(s.contains(999));
  EXPECT_FALSE(s.overflowed());
}

}  // namespace
}  // namespace ballast::map

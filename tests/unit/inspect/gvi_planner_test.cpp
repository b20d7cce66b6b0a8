// GVI, Algorithm 1 line by line on fully known maps painted from box worlds.
#include "mission/inspect/gvi_planner.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <set>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "unit/inspect/gvi_test_util.hpp"

namespace ballast::mission {
namespace {

using test::make_map;
using test::paint_world;
using test::room_config;
using test::room_world;

constexpr double kRes = 0.1;
const map::Aabb kRoom{{0.0, 0.0, 0.0}, {4.0, 4.0, 3.0}};

double angle_between(double a_rad, double b_rad) { return std::abs(wrap_angle_rad(a_rad - b_rad)); }

map::Esdf esdf_for(const map::VoxelMap& m, const map::Aabb& box, const GviConfig& c) {
  auto esdf = map::Esdf::create(m.grid(), m.voxel_count());
  EXPECT_TRUE(esdf.ok());
  EXPECT_TRUE(esdf->compute(m, esdf_region(box, c)).ok());
  return std::move(esdf).value();
}

// ---- line 1 ---------------------------------------------------------------------------------------------

TEST(GviViewpoints, GridViewpointsRespectTheDeltaRangeAndAreCollisionFree) {
  map::VoxelMap m = make_map(room_config(kRes));
  paint_world(m, room_world());
  GviConfig c = test::room_gvi_config();
  const map::Aabb box = inspection_box(kRoom, c);
  const map::Esdf esdf = esdf_for(m, box, c);
  std::vector<Viewpoint> vps;
  const ViewpointStats stats = generate_viewpoints(m, esdf, box, c, vps);
  ASSERT_GT(vps.size(), 50U);
  EXPECT_EQ(stats.grid_points, vps.size() + stats.rejected_distance + stats.rejected_collision);
  EXPECT_GT(stats.rejected_distance, 0U);  // the room's centre is farther than δ_max from everything
  for (const Viewpoint& vp : vps) {
    EXPECT_GE(vp.clearance_m, c.delta_min_m);
    EXPECT_LE(vp.clearance_m, c.delta_max_m);
    // The ESDF is exact at voxel centres and trilinear in between: within a voxel of the true distance.
    const double truth = test::brute_force_clearance_m(m, vp.position_enu_m);
    EXPECT_NEAR(vp.clearance_m, truth, kRes) << vp.position_enu_m.transpose();
    EXPECT_EQ(map::box_collision(m, vp.position_enu_m, c.robot), map::CollisionStatus::kFree);
    EXPECT_TRUE(box.contains(vp.position_enu_m));
  }
}

TEST(GviViewpoints, YawFacesTheNearestWall) {
  map::VoxelMap m = make_map(room_config(kRes));
  paint_world(m, room_world());
  const GviConfig c = test::room_gvi_config();
  const map::Aabb box = inspection_box(kRoom, c);
  const map::Esdf esdf = esdf_for(m, box, c);
  std::vector<Viewpoint> vps;
  generate_viewpoints(m, esdf, box, c, vps);
  int checked = 0;
  for (const Viewpoint& vp : vps) {
    const Eigen::Vector3d& p = vp.position_enu_m;
    // Distances to the walls −x, +x, −y, +y and their headings; floor and ceiling for comparison.
    const double wall[4] = {p.x() - 0.0, 4.0 - p.x(), p.y() - 0.0, 4.0 - p.y()};
    const double heading[4] = {std::numbers::pi, 0.0, -0.5 * std::numbers::pi, 0.5 * std::numbers::pi};
    int nearest = 0;
    for (int k = 1; k < 4; ++k) nearest = wall[k] < wall[nearest] ? k : nearest;
    double second = std::min(p.z(), 3.0 - p.z());
    for (int k = 0; k < 4; ++k) second = k != nearest ? std::min(second, wall[k]) : second;
    if (second - wall[nearest] < 0.15) continue;  // no clear nearest wall (corners, floor, ceiling)
    ASSERT_TRUE(vp.yaw_from_gradient) << p.transpose();
    EXPECT_LT(angle_between(vp.yaw_rad, heading[nearest]), 0.1) << p.transpose() << " yaw " << vp.yaw_rad;
    ++checked;
  }
  EXPECT_GT(checked, 20);
}

TEST(GviViewpoints, HeightCapClipsTheBox) {
  map::VoxelMap m = make_map(room_config(kRes));
  paint_world(m, room_world());
  GviConfig c = test::room_gvi_config();
  c.max_height_m = 1.6;
  const map::Aabb box = inspection_box(kRoom, c);
  EXPECT_DOUBLE_EQ(box.max_m.z(), 1.6);
  const map::Esdf esdf = esdf_for(m, box, c);
  std::vector<Viewpoint> vps;
  generate_viewpoints(m, esdf, box, c, vps);
  ASSERT_FALSE(vps.empty());
  for (const Viewpoint& vp : vps) EXPECT_LE(vp.position_enu_m.z(), 1.6);
}

TEST(GviViewpoints, UnknownSpaceGetsNoViewpoint) {
  map::VoxelMap m = make_map(room_config(kRes));
  // Only the half x < 2 of the room is known, as if the rest were not explored yet.
  m.clear();
  for (map::VoxelIndex v = 0; v < m.voxel_count(); ++v) {
    const Eigen::Vector3d p = m.grid().center_of(v);
    if (p.x() > 2.0) continue;
    m.set_log_odds(v, kRoom.contains(p) ? m.clamp_min_log_odds() : m.clamp_max_log_odds());
  }
  const GviConfig c = test::room_gvi_config();
  const map::Aabb box = inspection_box(kRoom, c);
  const map::Esdf esdf = esdf_for(m, box, c);
  std::vector<Viewpoint> vps;
  generate_viewpoints(m, esdf, box, c, vps);
  ASSERT_FALSE(vps.empty());
  for (const Viewpoint& vp : vps) EXPECT_LT(vp.position_enu_m.x() + c.robot.half_extents_m().x(), 2.0 + 1e-9);
}

TEST(GviViewpoints, ExtraHeadingsShareTheirPointsGraphVertex) {
  map::VoxelMap m = make_map(room_config(kRes));
  paint_world(m, room_world());
  GviConfig c = test::room_gvi_config();
  const map::Aabb box = inspection_box(kRoom, c);
  const map::Esdf esdf = esdf_for(m, box, c);
  std::vector<Viewpoint> one;
  generate_viewpoints(m, esdf, box, c, one);
  c.yaws_per_point = 4;
  std::vector<Viewpoint> four;
  generate_viewpoints(m, esdf, box, c, four);
  ASSERT_EQ(four.size(), 4 * one.size());
  for (std::size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(four[4 * i].yaw_rad, one[i].yaw_rad);  // the ESDF heading first
    for (int k = 1; k < 4; ++k) {
      EXPECT_EQ(four[4 * i + k].position_enu_m, one[i].position_enu_m);
      EXPECT_NEAR(angle_between(four[4 * i + k].yaw_rad, one[i].yaw_rad),
                  k == 2 ? std::numbers::pi : 0.5 * std::numbers::pi, 1e-9);
    }
  }
  InspectionGraph g;
  build_graph(m, four, {1.0, 1.0, 1.2}, c, g);
  EXPECT_EQ(g.vertex_count(), one.size() + 1);
  for (std::size_t i = 0; i < four.size(); ++i) {
    EXPECT_EQ(g.vertex_of_viewpoint(static_cast<std::int32_t>(i)), static_cast<VertexId>(1 + i / 4));
  }
}

TEST(GviViewpoints, BoundaryLayersPutAViewpointJustUnderTheCeilingAndAboveTheFloor) {
  map::VoxelMap m = make_map(room_config(kRes));
  paint_world(m, room_world());
  GviConfig c = test::room_gvi_config();
  c.delta_min_m = 0.25;
  c.grid_spacing_m = 0.6;  // grid heights 0, 0.6, … 3.0: the top kept layer (2.4) is 0.35 m under the limit
  const map::Aabb box = inspection_box(kRoom, c);
  const map::Esdf esdf = esdf_for(m, box, c);
  std::vector<Viewpoint> grid_only;
  generate_viewpoints(m, esdf, box, c, grid_only);
  c.boundary_layers = true;
  std::vector<Viewpoint> vps;
  const ViewpointStats stats = generate_viewpoints(m, esdf, box, c, vps);
  ASSERT_GT(stats.boundary_points, 0U);
  EXPECT_EQ(vps.size(), grid_only.size() + stats.boundary_points);
  // The grid's points come first, unchanged.
  for (std::size_t i = 0; i < grid_only.size(); ++i) EXPECT_EQ(vps[i].position_enu_m, grid_only[i].position_enu_m);
  double grid_top = -1e9;
  double grid_bottom = 1e9;
  for (const Viewpoint& vp : grid_only) {
    grid_top = std::max(grid_top, vp.position_enu_m.z());
    grid_bottom = std::min(grid_bottom, vp.position_enu_m.z());
  }
  // The highest a viewpoint can be: the robot box with its margin under the ceiling (z = 3.0), and at δ_min
  // from it (the ESDF measures to voxel centres: within a voxel); the lowest likewise over the floor (z = 0).
  const double top_limit = 3.0 - std::max(c.robot.half_extents_m().z(), c.delta_min_m);
  const double bottom_limit = std::max(c.robot.half_extents_m().z(), c.delta_min_m);
  double top = -1e9;
  double bottom = 1e9;
  for (std::size_t i = grid_only.size(); i < vps.size(); ++i) {
    const Viewpoint& vp = vps[i];
    EXPECT_GE(vp.clearance_m, c.delta_min_m);
    EXPECT_LE(vp.clearance_m, c.delta_max_m);
    EXPECT_EQ(map::box_collision(m, vp.position_enu_m, c.robot), map::CollisionStatus::kFree);
    top = std::max(top, vp.position_enu_m.z());
    bottom = std::min(bottom, vp.position_enu_m.z());
  }
  EXPECT_GT(top, grid_top + 0.5 * c.grid_spacing_m - 1e-9);
  EXPECT_LE(top, top_limit + kRes);
  EXPECT_GE(top, top_limit - c.boundary_layer_step_m - kRes);
  EXPECT_LT(bottom, grid_bottom - 0.5 * c.grid_spacing_m + 1e-9);
  EXPECT_GE(bottom, bottom_limit - kRes);
  EXPECT_LE(bottom, bottom_limit + c.boundary_layer_step_m + kRes);
}

TEST(GviViewpoints, TheRefinedBoundaryLayerFindsAWindowNarrowerThanItsStep) {
  // A shelf over the whole room, its top face at 2.5 m, 0.5 m under the ceiling: the robot box (0.22 m half
  // height with its margin) fits between the two only with its centre in [2.72, 2.78] — 6 cm, less than the 13 cm
  // step, whose heights from Bⁱ's top (3.2 m) are 2.81 and 2.68 there.
  test::map_scene::BoxWorld world = room_world();
  world.obstacles.push_back({{0.0, 0.0, 2.3}, {4.0, 4.0, 2.5}});
  map::VoxelMap m = make_map(room_config(kRes));
  paint_world(m, world);
  GviConfig c = test::room_gvi_config();
  c.delta_min_m = 0.25;
  c.grid_spacing_m = 0.6;
  c.boundary_layers = true;
  c.boundary_layer_step_m = 0.13;
  const map::Aabb box = inspection_box(kRoom, c);
  const map::Esdf esdf = esdf_for(m, box, c);
  auto keeps = [&](const Eigen::Vector3d& p) {  // line 1's rules
    const map::Esdf::Sample d = esdf.sample(p);
    return d.valid && d.distance_m >= c.delta_min_m && d.distance_m <= c.delta_max_m &&
           map::box_collision(m, p, c.robot) == map::CollisionStatus::kFree;
  };
  auto above_shelf = [](const std::vector<Viewpoint>& vps) {
    std::vector<Viewpoint> out;
    for (const Viewpoint& vp : vps) {
      if (vp.position_enu_m.z() > 2.5) out.push_back(vp);
    }
    return out;
  };
  std::vector<Viewpoint> stepped;
  generate_viewpoints(m, esdf, box, c, stepped);
  EXPECT_TRUE(above_shelf(stepped).empty()) << "the step's heights both miss the window";
  c.boundary_layer_refine_m = 0.005;
  std::vector<Viewpoint> refined;
  generate_viewpoints(m, esdf, box, c, refined);
  const std::vector<Viewpoint> top = above_shelf(refined);
  ASSERT_FALSE(top.empty());
  for (const Viewpoint& vp : top) {
    const Eigen::Vector3d& p = vp.position_enu_m;
    EXPECT_TRUE(keeps(p)) << p.transpose();
    // The highest height line 1 keeps in this column, by a 1 mm scan: the layer is within the refinement of it.
    double highest = -1.0;
    for (double z = box.max_m.z(); z > 2.5; z -= 0.001) {
      if (keeps({p.x(), p.y(), z})) {
        highest = z;
        break;
      }
    }
    ASSERT_GT(highest, 2.5) << p.transpose();
    EXPECT_GE(p.z(), highest - c.boundary_layer_refine_m - 1e-3) << p.transpose();
  }
}

TEST(GviViewpoints, TheCapRingFacesEachWallSquareOnJustUnderTheCapAndOnlyUnderACap) {
  // The 4 × 4 × 3 m room flown under a 2.0 m cap: the band of wall above the cap is in view within δ_max only from
  // just under it, about δ_max·cos 32° from the wall. The ring adds, per wall, lines δ_min … δ_max from it, each
  // point at the highest height line 1 keeps within cap_ring_depth_m of the cap, looking at that wall square on.
  // With δ_min 0.5 m, δ_max 1.25 m and a 0.25 m spacing the lines are 0.5, 0.75, 1.0 and 1.25 m from each wall.
  map::VoxelMap m = make_map(room_config(kRes));
  paint_world(m, room_world());
  GviConfig c = test::room_gvi_config();
  c.max_height_m = 2.0;
  c.boundary_layers = true;
  c.boundary_layer_step_m = 0.05;
  c.boundary_layer_refine_m = 0.005;
  c.cap_ring_spacing_m = 0.25;
  const map::Aabb box = inspection_box(kRoom, c);
  ASSERT_DOUBLE_EQ(box.max_m.z(), 2.0);
  const map::Esdf esdf = esdf_for(m, box, c);
  auto keeps = [&](const Eigen::Vector3d& p) {  // line 1's rules
    const map::Esdf::Sample d = esdf.sample(p);
    return d.valid && d.distance_m >= c.delta_min_m && d.distance_m <= c.delta_max_m &&
           map::box_collision(m, p, c.robot) == map::CollisionStatus::kFree;
  };
  std::vector<Viewpoint> vps;
  const ViewpointStats stats = generate_viewpoints(m, esdf, box, c, vps);
  ASSERT_GT(stats.cap_ring_points, 0U);
  // The ring's points come after the grid's and the layers' (one heading each), in a fixed order.
  const std::size_t first_ring = vps.size() - stats.cap_ring_points;
  const double heading[4] = {-0.5 * std::numbers::pi, 0.0, 0.5 * std::numbers::pi, std::numbers::pi};
  std::array<int, 4> per_wall{};
  int near_best_distance = 0;
  for (std::size_t i = first_ring; i < vps.size(); ++i) {
    const Eigen::Vector3d& p = vps[i].position_enu_m;
    EXPECT_TRUE(keeps(p)) << p.transpose();
    EXPECT_LE(p.z(), box.max_m.z() + 1e-9);
    EXPECT_GE(p.z(), box.max_m.z() - c.cap_ring_depth_m - 1e-9);
    const double wall[4] = {p.y(), 4.0 - p.x(), 4.0 - p.y(), p.x()};  // south, east, north, west
    int w = -1;
    for (int k = 0; k < 4; ++k) {
      if (angle_between(vps[i].yaw_rad, heading[k]) < 1e-9) w = k;
    }
    ASSERT_GE(w, 0) << "yaw " << vps[i].yaw_rad << " faces no wall square on";
    ++per_wall[static_cast<std::size_t>(w)];
    // On one of the lines δ_min, δ_min + spacing, … ≤ δ_max from the wall it faces.
    const double lines = (wall[w] - c.delta_min_m) / c.cap_ring_spacing_m;
    EXPECT_NEAR(lines, std::round(lines), 1e-9) << p.transpose();
    EXPECT_GE(wall[w], c.delta_min_m - 1e-9);
    EXPECT_LE(wall[w], c.delta_max_m + 1e-9);
    if (std::abs(wall[w] - 1.0) < 1e-9) ++near_best_distance;
    // The highest height line 1 keeps here, by a 1 mm scan: the point is within the refinement of it.
    double highest = -1.0;
    for (double z = box.max_m.z(); z > box.max_m.z() - c.cap_ring_depth_m; z -= 0.001) {
      if (keeps({p.x(), p.y(), z})) {
        highest = z;
        break;
      }
    }
    EXPECT_GE(p.z(), highest - c.boundary_layer_refine_m - 1e-3) << p.transpose();
  }
  for (int k = 0; k < 4; ++k) EXPECT_GT(per_wall[static_cast<std::size_t>(k)], 0) << "wall " << k;
  EXPECT_GT(near_best_distance, 0) << "a line 1.0 m from a wall (≈ δ_max·cos 32°)";
  // No cap, no ring: the same room with the box's top at the prior's (a cap above Bⁱ's top, the same).
  c.max_height_m = std::numeric_limits<double>::infinity();
  const map::Aabb open_box = inspection_box(kRoom, c);
  const map::Esdf open_esdf = esdf_for(m, open_box, c);
  std::vector<Viewpoint> open;
  EXPECT_EQ(generate_viewpoints(m, open_esdf, open_box, c, open).cap_ring_points, 0U);
  c.max_height_m = 10.0;
  EXPECT_EQ(generate_viewpoints(m, open_esdf, inspection_box(kRoom, c), c, open).cap_ring_points, 0U);
  // The ring does not need the boundary layers: the same points without them.
  c.max_height_m = 2.0;
  c.boundary_layers = false;
  std::vector<Viewpoint> without_layers;
  const ViewpointStats no_layers = generate_viewpoints(m, esdf, box, c, without_layers);
  ASSERT_EQ(no_layers.cap_ring_points, stats.cap_ring_points);
  for (std::size_t i = 0; i < stats.cap_ring_points; ++i) {
    EXPECT_EQ(without_layers[without_layers.size() - stats.cap_ring_points + i].position_enu_m,
              vps[first_ring + i].position_enu_m);
  }
  c.boundary_layers = true;
  // Off: none either.
  c.cap_ring_spacing_m = 0.0;
  std::vector<Viewpoint> off;
  EXPECT_EQ(generate_viewpoints(m, esdf, box, c, off).cap_ring_points, 0U);
  EXPECT_EQ(off.size(), first_ring);  // the ring only adds
  for (const double bad : {-0.1, 0.001, std::nan("")}) {
    GviConfig v;
    v.cap_ring_spacing_m = bad;
    ASSERT_FALSE(validate(v).ok()) << bad;
    EXPECT_NE(validate(v).error().message.find("cap_ring_spacing_m"), std::string::npos);
  }
  GviConfig v;
  v.cap_ring_depth_m = 0.0;
  ASSERT_FALSE(validate(v).ok());
  EXPECT_NE(validate(v).error().message.find("cap_ring_depth_m"), std::string::npos);
}

TEST(GviViewpoints, TheRefinedLayerFindsAWindowThatDeltaMinBoundsBetweenVoxelFaces) {
  // At 0.05 m voxels with δ_min = the box's half height (0.2 m) + 0.03 m, the mission's rule: under a flat ceiling at
  // 3.0 m (its voxels' centres at 3.025 m) δ_min, not the box, bounds the layer from above (2.795 m). A block beside
  // and under the columns x ≥ 1.7 m (from x 1.95 m, 1.0 to 2.53 m high: the voxels with their centre in it reach 2.55
  // m; the grid keeps points under it, so the floor layer stays down there) bounds it from below where the box overlaps
  // it (2.75 m). The window [2.75, 2.795] m holds none of the heights where the box's top meets a voxel face
  // (2.80, 2.75 − 1 µm) nor the step's (2.81, 2.68 m); δ_min's own height (2.795 − 1 µm) is in it.
  constexpr double kFine = 0.05;
  test::map_scene::BoxWorld world = room_world();
  world.obstacles.push_back({{1.95, 0.0, 1.0}, {4.0, 4.0, 2.53}});
  map::VoxelMap m = make_map(room_config(kFine));
  paint_world(m, world);
  GviConfig c = test::room_gvi_config();
  c.robot.size_m.z() = 2.0 * (0.2 - c.robot.margin_m);
  c.delta_min_m = c.robot.half_extents_m().z() + 0.03;
  c.grid_spacing_m = 0.6;
  c.boundary_layers = true;
  c.boundary_layer_step_m = 0.13;
  const map::Aabb box = inspection_box(kRoom, c);
  const map::Esdf esdf = esdf_for(m, box, c);
  auto over_the_block = [&](const std::vector<Viewpoint>& vps) {
    std::vector<Eigen::Vector3d> out;
    for (const Viewpoint& vp : vps) {
      const Eigen::Vector3d& p = vp.position_enu_m;
      if (p.x() + c.robot.half_extents_m().x() > 1.95 && p.z() > 2.6) out.push_back(p);
    }
    return out;
  };
  std::vector<Viewpoint> stepped;
  generate_viewpoints(m, esdf, box, c, stepped);
  for (const Eigen::Vector3d& p : over_the_block(stepped)) ADD_FAILURE() << "the step found " << p.transpose();
  c.boundary_layer_refine_m = 0.005;
  std::vector<Viewpoint> refined;
  generate_viewpoints(m, esdf, box, c, refined);
  const std::vector<Eigen::Vector3d> found = over_the_block(refined);
  ASSERT_FALSE(found.empty()) << "the window holds a layer point";
  const double limit = 3.0 + 0.5 * kFine - c.delta_min_m;
  for (const Eigen::Vector3d& p : found) {
    EXPECT_EQ(map::box_collision(m, p, c.robot), map::CollisionStatus::kFree) << p.transpose();
    EXPECT_GE(esdf.sample(p).distance_m, c.delta_min_m) << p.transpose();
    EXPECT_LE(p.z(), limit + 1e-6) << p.transpose();
    EXPECT_GE(p.z(), limit - c.boundary_layer_refine_m - 1e-6) << p.transpose();
  }
}

TEST(GviViewpoints, TheStaggeredCeilingLayerAddsPointsAtTheCellCentresAtTheLayersHeight) {
  map::VoxelMap m = make_map(room_config(kRes));
  paint_world(m, room_world());
  GviConfig c = test::room_gvi_config();
  c.delta_min_m = 0.25;
  c.grid_spacing_m = 0.6;
  c.boundary_layers = true;
  const map::Aabb box = inspection_box(kRoom, c);
  const map::Esdf esdf = esdf_for(m, box, c);
  std::vector<Viewpoint> plain;
  const ViewpointStats plain_stats = generate_viewpoints(m, esdf, box, c, plain);
  c.boundary_layer_staggered = true;
  std::vector<Viewpoint> vps;
  const ViewpointStats stats = generate_viewpoints(m, esdf, box, c, vps);
  ASSERT_GT(stats.boundary_points, plain_stats.boundary_points);
  ASSERT_EQ(vps.size(), plain.size() + (stats.boundary_points - plain_stats.boundary_points) *
                                           static_cast<std::size_t>(c.yaws_per_point));
  double plain_top = -1e9;
  for (const Viewpoint& vp : plain) plain_top = std::max(plain_top, vp.position_enu_m.z());
  // Every added point: half a spacing off the grid's columns in x and y, at the ceiling layer's height (a flat
  // ceiling), and a valid viewpoint.
  const double s = c.grid_spacing_m;
  const Eigen::Vector3d first = plain.front().position_enu_m;
  for (std::size_t i = plain.size(); i < vps.size(); ++i) {
    const Eigen::Vector3d& p = vps[i].position_enu_m;
    const double fx = (p.x() - first.x()) / s - std::floor((p.x() - first.x()) / s);
    const double fy = (p.y() - first.y()) / s - std::floor((p.y() - first.y()) / s);
    EXPECT_NEAR(fx, 0.5, 1e-9) << p.transpose();
    EXPECT_NEAR(fy, 0.5, 1e-9) << p.transpose();
    EXPECT_NEAR(p.z(), plain_top, c.boundary_layer_step_m + 1e-9);
    EXPECT_GE(vps[i].clearance_m, c.delta_min_m);
    EXPECT_EQ(map::box_collision(m, p, c.robot), map::CollisionStatus::kFree);
  }
}

// ---- lines 2–3 ------------------------------------------------------------------------------------------

/// The room split by a 0.2 m wall at x = 2.0 … 2.2 with a 1.2 × 1.2 m door centred at y = 2, z = 1.5.
test::map_scene::BoxWorld split_room() {
  test::map_scene::BoxWorld w = room_world();
  w.obstacles.push_back({{2.0, 0.0, 0.0}, {2.2, 1.4, 3.0}});
  w.obstacles.push_back({{2.0, 2.6, 0.0}, {2.2, 4.0, 3.0}});
  w.obstacles.push_back({{2.0, 1.4, 0.0}, {2.2, 2.6, 0.9}});
  w.obstacles.push_back({{2.0, 1.4, 2.1}, {2.2, 2.6, 3.0}});
  return w;
}

/// Two clusters of viewpoints, one on each side of the wall, farther apart than ρ = 1 m.
std::vector<Viewpoint> two_clusters() {
  std::vector<Viewpoint> vps;
  for (const double x : {0.6, 1.1, 1.5, 2.8, 3.3}) {
    for (const double y : {1.0, 2.0, 3.0}) {
      Viewpoint vp;
      vp.position_enu_m = {x, y, 1.5};
      vps.push_back(vp);
    }
  }
  return vps;
}

TEST(GviGraph, BuildGraphJoinsOnlyFreeEdgesWithinRange) {
  map::VoxelMap m = make_map(room_config(kRes));
  paint_world(m, split_room());
  const GviConfig c = test::room_gvi_config();
  const std::vector<Viewpoint> vps = two_clusters();
  InspectionGraph g;
  const VertexId robot = build_graph(m, vps, {1.0, 1.5, 1.5}, c, g);
  EXPECT_EQ(robot, 0);
  ASSERT_EQ(g.vertex_count(), vps.size() + 1);
  EXPECT_GT(g.edge_count(), 0U);
  for (VertexId v = 0; v < static_cast<VertexId>(g.vertex_count()); ++v) {
    if (v > 0) {
      EXPECT_EQ(g.viewpoint(v), v - 1);
    }
    for (const GraphEdge& e : g.edges(v)) {
      EXPECT_LE(e.length_m, c.edge_range_m + 1e-12);
      EXPECT_EQ(map::segment_collision(m, g.position(v), g.position(e.to), c.robot), map::CollisionStatus::kFree);
    }
  }
  // Without extension the far cluster is out of reach.
  ShortestPaths sp;
  sp.run(g, robot);
  for (VertexId v = 1; v < static_cast<VertexId>(g.vertex_count()); ++v) {
    EXPECT_EQ(std::isfinite(sp.distance_m(v)), g.position(v).x() < 2.0) << g.position(v).transpose();
  }
}

TEST(GviGraph, GraphExtensionConnectsTwoSeparatedClusters) {
  map::VoxelMap m = make_map(room_config(kRes));
  paint_world(m, split_room());
  GviConfig c = test::room_gvi_config();
  c.max_extension_samples = 5000;
  const std::vector<Viewpoint> vps = two_clusters();
  InspectionGraph g;
  const VertexId robot = build_graph(m, vps, {1.0, 1.5, 1.5}, c, g);
  const std::size_t before = g.vertex_count();
  std::vector<std::uint8_t> reachable;
  const ExtensionStats stats = extend_graph(m, inspection_box(kRoom, c), c, robot, g, reachable);
  EXPECT_TRUE(stats.connected);
  EXPECT_EQ(stats.viewpoints_unreachable, 0);
  EXPECT_GT(stats.samples_added, 0);
  EXPECT_LT(stats.samples_drawn, c.max_extension_samples);  // it stopped as soon as it was connected
  EXPECT_EQ(g.vertex_count(), before + static_cast<std::size_t>(stats.samples_added));
  ASSERT_EQ(reachable.size(), vps.size());
  for (const std::uint8_t r : reachable) EXPECT_EQ(r, 1);
  ShortestPaths sp;
  sp.run(g, robot);
  for (VertexId v = 1; v <= static_cast<VertexId>(vps.size()); ++v) EXPECT_TRUE(std::isfinite(sp.distance_m(v)));
  for (VertexId v = 0; v < static_cast<VertexId>(g.vertex_count()); ++v) {
    for (const GraphEdge& e : g.edges(v)) {
      EXPECT_EQ(map::segment_collision(m, g.position(v), g.position(e.to), c.robot), map::CollisionStatus::kFree);
    }
  }
}

TEST(GviGraph, UnreachableViewpointsAreDroppedAndCounted) {
  map::VoxelMap m = make_map(room_config(kRes));
  test::map_scene::BoxWorld sealed = room_world();
  sealed.obstacles.push_back({{2.0, 0.0, 0.0}, {2.2, 4.0, 3.0}});  // no door
  paint_world(m, sealed);
  GviConfig c = test::room_gvi_config();
  c.max_extension_samples = 300;
  const std::vector<Viewpoint> vps = two_clusters();
  InspectionGraph g;
  const VertexId robot = build_graph(m, vps, {1.0, 1.5, 1.5}, c, g);
  std::vector<std::uint8_t> reachable;
  const ExtensionStats stats = extend_graph(m, inspection_box(kRoom, c), c, robot, g, reachable);
  EXPECT_FALSE(stats.connected);
  EXPECT_EQ(stats.samples_drawn, c.max_extension_samples);  // bounded
  EXPECT_EQ(stats.viewpoints_unreachable, 6);               // the cluster behind the wall
  for (std::size_t i = 0; i < vps.size(); ++i) EXPECT_EQ(reachable[i] != 0, vps[i].position_enu_m.x() < 2.0);
}

TEST(GviGraph, ExtensionIsDeterministicForASeed) {
  map::VoxelMap m = make_map(room_config(kRes));
  paint_world(m, split_room());
  GviConfig c = test::room_gvi_config();
  c.max_extension_samples = 5000;
  const std::vector<Viewpoint> vps = two_clusters();
  auto run = [&](std::uint64_t seed) {
    c.seed = seed;
    InspectionGraph g;
    const VertexId robot = build_graph(m, vps, {1.0, 1.5, 1.5}, c, g);
    std::vector<std::uint8_t> reachable;
    extend_graph(m, inspection_box(kRoom, c), c, robot, g, reachable);
    std::vector<double> coords;
    for (VertexId v = 0; v < static_cast<VertexId>(g.vertex_count()); ++v) {
      for (int k = 0; k < 3; ++k) coords.push_back(g.position(v)[k]);
    }
    return coords;
  };
  EXPECT_EQ(run(5), run(5));
  EXPECT_NE(run(5), run(6));
}

// ---- the whole algorithm --------------------------------------------------------------------------------

struct RoomPlan {
  map::VoxelMap map;
  map::CameraRays rays;
  GviPlanner planner;
  GviPlan plan;
};

RoomPlan plan_room(const GviConfig& c, const Eigen::Vector3d& robot = {1.0, 1.0, 1.2}) {
  map::VoxelMap m = make_map(room_config(kRes));
  test::map_scene::BoxWorld w = room_world();
  w.obstacles.push_back({{1.8, 1.8, 0.0}, {2.2, 2.2, 3.0}});  // a pillar: occlusion and a detour
  paint_world(m, w);
  map::CameraRays rays = test::coarse_camera();
  auto planner = GviPlanner::create(m.grid(), kRoom.size_m(), rays.directions_camera().size(), c);
  EXPECT_TRUE(planner.ok()) << (planner.ok() ? "" : planner.error().message);
  auto plan = planner->plan(m, rays, test::all_but_floor(), kRoom, robot);
  EXPECT_TRUE(plan.ok()) << (plan.ok() ? "" : plan.error().message);
  return {std::move(m), std::move(rays), std::move(planner).value(), std::move(plan).value()};
}

TEST(GviPlan, OpenPathCostEqualsTheConcatenatedPath) {
  GviConfig c = test::room_gvi_config();
  c.shortcut = false;
  const RoomPlan r = plan_room(c);
  const GviPlan& p = r.plan;
  ASSERT_GT(p.stats.selected, 3U);
  ASSERT_EQ(p.order.order.size(), p.stats.selected + 1);
  EXPECT_EQ(p.order.order[0], 0);
  EXPECT_DOUBLE_EQ(p.order.cost_m, tsp::open_path_cost(p.order.costs_m, p.order.order));
  EXPECT_NEAR(path_length_m(p.path), p.order.cost_m, 1e-9);
  EXPECT_EQ(p.path.front().position_enu_m, Eigen::Vector3d(1.0, 1.0, 1.2));
}

TEST(GviPlan, OpenPathCostEqualsTheConcatenatedPathWithSeveralHeadings) {
  GviConfig c = test::room_gvi_config();
  c.shortcut = false;
  c.yaws_per_point = 3;
  const RoomPlan r = plan_room(c);
  ASSERT_GT(r.plan.stats.selected, 3U);
  EXPECT_NEAR(path_length_m(r.plan.path), r.plan.order.cost_m, 1e-9);
}

TEST(GviPlan, ViewpointsAreStopsWithTheirYawInVisitingOrder) {
  const GviConfig c = test::room_gvi_config();
  const RoomPlan r = plan_room(c);
  const GviPlan& p = r.plan;
  std::vector<const Waypoint*> stops;
  for (const Waypoint& w : p.path) {
    if (w.stop) stops.push_back(&w);
  }
  ASSERT_EQ(stops.size(), p.visit_viewpoints.size());
  ASSERT_EQ(p.visit_viewpoints.size(), p.stats.selected);
  for (std::size_t k = 0; k < stops.size(); ++k) {
    const Viewpoint& vp = r.planner.viewpoints()[static_cast<std::size_t>(p.visit_viewpoints[k])];
    EXPECT_EQ(stops[k]->position_enu_m, vp.position_enu_m);
    EXPECT_EQ(stops[k]->yaw_mode, YawMode::kFixed);
    EXPECT_EQ(stops[k]->yaw_rad, vp.yaw_rad);
    EXPECT_EQ(stops[k]->dwell_s, c.viewpoint_dwell_s);
  }
  EXPECT_TRUE(p.path.back().stop);  // the path ends at a viewpoint
}

TEST(GviPlan, ShortcutsKeepClearanceAndNeverSkipAViewpoint) {
  GviConfig c = test::room_gvi_config();
  c.min_gain_voxels = 60;  // fewer, farther apart viewpoints: legs with intermediate vertices
  c.shortcut = false;
  const RoomPlan longer = plan_room(c);
  ASSERT_GT(longer.plan.path.size(), longer.plan.visit_viewpoints.size() + 1);
  c.shortcut = true;
  const RoomPlan shorter = plan_room(c);
  EXPECT_EQ(shorter.plan.visit_viewpoints, longer.plan.visit_viewpoints);  // same selection and order
  EXPECT_LT(shorter.plan.stats.path_m, longer.plan.stats.path_m);
  EXPECT_LT(shorter.plan.path.size(), longer.plan.path.size());
  for (std::size_t i = 0; i + 1 < shorter.plan.path.size(); ++i) {
    EXPECT_EQ(map::segment_collision(shorter.map, shorter.plan.path[i].position_enu_m,
                                     shorter.plan.path[i + 1].position_enu_m, c.robot),
              map::CollisionStatus::kFree)
        << "segment " << i;
  }
}

TEST(GviPlan, RoundedCornersAreCutWhereTheChordIsFreeAndKeepStopsAndYaws) {
  // An L-shaped leg in the empty room: the corner at (2, 1) turns 90°; cut 0.2 m back along both segments (a
  // quarter of the 1 m segments caps it at 0.25). Both new waypoints carry the corner's yaw; the stops stay.
  map::VoxelMap m = make_map(room_config(kRes));
  paint_world(m, room_world());
  const map::RobotBox robot = map::turning_box(map::RobotBox{});
  Path path(4);
  path[0].position_enu_m = {1.0, 1.0, 1.5};
  path[0].stop = true;
  path[1].position_enu_m = {2.0, 1.0, 1.5};
  path[1].yaw_rad = 0.7;
  path[1].yaw_mode = YawMode::kFixed;
  path[1].max_speed_mps = 0.6;
  path[2].position_enu_m = {2.0, 2.0, 1.5};
  path[2].stop = true;
  path[3].position_enu_m = {2.0, 3.0, 1.5};
  std::vector<std::size_t> visits{1, 2, 3};
  const Path once = round_gvi_corners(m, robot, path, 0.2, 1, 0.2, &visits);
  ASSERT_EQ(once.size(), 5U);
  EXPECT_TRUE(once[1].position_enu_m.isApprox(Eigen::Vector3d(1.8, 1.0, 1.5)));
  EXPECT_TRUE(once[2].position_enu_m.isApprox(Eigen::Vector3d(2.0, 1.2, 1.5)));
  for (const std::size_t k : {1U, 2U}) {
    EXPECT_EQ(once[k].yaw_rad, 0.7);
    EXPECT_EQ(once[k].yaw_mode, YawMode::kFixed);
    EXPECT_EQ(once[k].max_speed_mps, 0.6);
  }
  EXPECT_TRUE(once[3].stop);  // the stop at (2, 2) is not cut
  EXPECT_EQ(once[3].position_enu_m, path[2].position_enu_m);
  EXPECT_EQ(visits, (std::vector<std::size_t>{1, 3, 4}));
  EXPECT_LT(path_length_m(once), path_length_m(path));
  // Two passes: the two 45° corners are cut again (a quarter of the 0.28 m chord); never longer, every piece free.
  const Path twice = round_gvi_corners(m, robot, path, 0.2, 2);
  EXPECT_EQ(twice.size(), 7U);
  EXPECT_LT(path_length_m(twice), path_length_m(once));
  for (std::size_t i = 0; i + 1 < twice.size(); ++i) {
    EXPECT_EQ(map::segment_collision(m, twice[i].position_enu_m, twice[i + 1].position_enu_m, robot),
              map::CollisionStatus::kFree);
  }
  // A pillar inside the corner blocks the chord: the corner stays.
  test::map_scene::BoxWorld pillar = room_world();
  pillar.obstacles.push_back({{1.75, 1.25, 0.0}, {1.85, 1.35, 3.0}});
  map::VoxelMap blocked = make_map(room_config(kRes));
  paint_world(blocked, pillar);
  const Path kept = round_gvi_corners(blocked, robot, path, 0.2, 1);
  ASSERT_EQ(kept.size(), path.size());
  EXPECT_EQ(kept[1].position_enu_m, path[1].position_enu_m);
  // A wall 0.45 m beyond the corner (x = 2.45 … ): the chord is free, but a vehicle overshooting the corner by
  // 0.2 m would put the box (0.32 m half width) into it — kept sharp with the overshoot check, cut without.
  test::map_scene::BoxWorld wall = room_world();
  wall.obstacles.push_back({{2.45, 0.0, 0.0}, {2.6, 4.0, 3.0}});
  map::VoxelMap near_wall = make_map(room_config(kRes));
  paint_world(near_wall, wall);
  ASSERT_EQ(map::segment_collision(near_wall, path[0].position_enu_m, path[1].position_enu_m, robot),
            map::CollisionStatus::kFree);
  EXPECT_EQ(round_gvi_corners(near_wall, robot, path, 0.2, 1, 0.2).size(), path.size());
  EXPECT_EQ(round_gvi_corners(near_wall, robot, path, 0.2, 1, 0.0).size(), path.size() + 1);
  // A reversal (out and straight back) has no bisector: it stays, nothing becomes NaN.
  Path back_again(3);
  back_again[0].position_enu_m = {1.0, 1.0, 1.5};
  back_again[1].position_enu_m = {2.0, 1.0, 1.5};
  back_again[2].position_enu_m = {1.0, 1.0, 1.5};
  const Path reversed = round_gvi_corners(m, robot, back_again, 0.2, 2, 0.2);
  ASSERT_EQ(reversed.size(), back_again.size());
  EXPECT_EQ(reversed[1].position_enu_m, back_again[1].position_enu_m);
  // Off: the path as it was.
  EXPECT_EQ(round_gvi_corners(m, robot, path, 0.0, 2).size(), path.size());
  GviConfig c;
  c.corner_passes = 5;
  EXPECT_FALSE(validate(c).ok());
}

TEST(GviPlan, CornerArcsAreWidenedOnlyWhereTheWiderArcsSweepIsFree) {
  // A right angle at (2, 1) between 1.5 m legs, flown on guidance's 0.6 m arcs. At guidance's own 0.04 m the arc
  // passes 0.04 m inside the corner; widened to 0.3 m the arc is the full 0.6 m one, 0.25 m inside (its middle at
  // (1.82, 1.18)), the robot box there reaching x 1.50 and y 1.50 — into the inside of the corner, which neither
  // leg's box covers (they reach x 1.68 and y 1.32).
  map::VoxelMap m = make_map(room_config(kRes));
  paint_world(m, room_world());
  const map::RobotBox robot = map::turning_box(map::RobotBox{});
  GuidanceConfig guidance;
  guidance.corner_blend_m = 0.6;
  guidance.corner_blend_tolerance_m = 0.04;
  Path path(4);
  path[0].position_enu_m = {0.5, 1.0, 1.5};
  path[1].position_enu_m = {2.0, 1.0, 1.5};
  path[2].position_enu_m = {2.0, 2.5, 1.5};
  path[2].stop = true;  // a stop is never blended
  path[3].position_enu_m = {3.0, 2.5, 1.5};
  Path free_room = path;
  EXPECT_EQ(widen_corner_arcs(m, robot, guidance, 0.3, free_room), 1U);
  EXPECT_EQ(free_room[1].blend_tolerance_m, 0.3);
  EXPECT_EQ(free_room[2].blend_tolerance_m, 0.0);
  // Through the viewpoint: the corner moves out along its bisector by the arc's depth (0.6 m · tan 22.5° = 0.25 m),
  // so the arc's middle — where the reference is when it reaches the viewpoint — lies on the viewpoint (within
  // the change of the turn the move makes: here under 2 cm); stops and the ends do not move.
  Path through = path;
  const std::vector<std::size_t> visits{1, 2, 3};
  EXPECT_EQ(widen_corner_arcs(m, robot, guidance, 0.3, through, visits, VisitArcs::kThrough), 1U);
  EXPECT_EQ(through[1].blend_tolerance_m, 0.3);
  EXPECT_GT((through[1].position_enu_m - path[1].position_enu_m).norm(), 0.2);
  EXPECT_GT(through[1].position_enu_m.x(), 2.0);  // outwards: beyond the corner in x, before it in y
  EXPECT_LT(through[1].position_enu_m.y(), 1.0);
  const double bt = corner_blend_half_width(through[0].position_enu_m, through[1].position_enu_m,
                                            through[2].position_enu_m, guidance.corner_blend_m, 0.3);
  const CornerArc moved_arc =
      corner_arc(through[0].position_enu_m, through[1].position_enu_m, through[2].position_enu_m, bt);
  EXPECT_LT((moved_arc.point(0.5) - path[1].position_enu_m).norm(), 0.02);
  for (const std::size_t k : {0U, 2U, 3U}) EXPECT_EQ(through[k].position_enu_m, path[k].position_enu_m);
  // Kept: a viewpoint's corner keeps guidance's own arc; widened like any other corner by default.
  Path kept = path;
  EXPECT_EQ(widen_corner_arcs(m, robot, guidance, 0.3, kept, visits, VisitArcs::kKeep), 0U);
  EXPECT_EQ(kept[1].blend_tolerance_m, 0.0);
  EXPECT_EQ(kept[1].position_enu_m, path[1].position_enu_m);
  // Checked: the planner's verdict on the camera at the wider arc's middle decides (asked with that point).
  Path refused = path;
  Eigen::Vector3d asked = Eigen::Vector3d::Zero();
  const auto no = [&](std::size_t waypoint, const Eigen::Vector3d& middle) {
    EXPECT_EQ(waypoint, 1U);
    asked = middle;
    return false;
  };
  EXPECT_EQ(widen_corner_arcs(m, robot, guidance, 0.3, refused, visits, VisitArcs::kChecked, no), 0U);
  EXPECT_EQ(refused[1].blend_tolerance_m, 0.0);
  EXPECT_GT((asked - path[1].position_enu_m).norm(), 0.05);  // the half tolerance's middle, the last one asked
  Path accepted = path;
  const auto yes = [](std::size_t, const Eigen::Vector3d&) { return true; };
  EXPECT_EQ(widen_corner_arcs(m, robot, guidance, 0.3, accepted, visits, VisitArcs::kChecked, yes), 1U);
  EXPECT_EQ(accepted[1].blend_tolerance_m, 0.3);
  Path widened = path;
  EXPECT_EQ(widen_corner_arcs(m, robot, guidance, 0.3, widened, visits, VisitArcs::kWiden), 1U);
  EXPECT_EQ(widened[1].position_enu_m, path[1].position_enu_m);
  // Not wider than guidance's own, or no arcs: nothing to do.
  Path same = path;
  EXPECT_EQ(widen_corner_arcs(m, robot, guidance, 0.04, same), 0U);
  GuidanceConfig sharp = guidance;
  sharp.corner_blend_m = 0.0;
  EXPECT_EQ(widen_corner_arcs(m, robot, sharp, 0.3, same), 0U);
  EXPECT_EQ(same[1].blend_tolerance_m, 0.0);

  // A post inside the corner, out of both legs' boxes: the 0.3 m arc would sweep the box into it.
  test::map_scene::BoxWorld post = room_world();
  post.obstacles.push_back({{1.52, 1.42, 0.0}, {1.58, 1.48, 3.0}});
  map::VoxelMap inside = make_map(room_config(kRes));
  paint_world(inside, post);
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    ASSERT_EQ(map::segment_collision(inside, path[i].position_enu_m, path[i + 1].position_enu_m, robot),
              map::CollisionStatus::kFree)
        << "leg " << i;
  }
  Path blocked = path;
  widen_corner_arcs(inside, robot, guidance, 0.3, blocked);
  EXPECT_LT(blocked[1].blend_tolerance_m, 0.3);
  // Whatever it kept, the arc it will be flown on is free.
  const double tolerance = blocked[1].blend_tolerance_m > 0.0 ? blocked[1].blend_tolerance_m : 0.04;
  const double b = corner_blend_half_width(path[0].position_enu_m, path[1].position_enu_m, path[2].position_enu_m,
                                           guidance.corner_blend_m, tolerance);
  const CornerArc arc = corner_arc(path[0].position_enu_m, path[1].position_enu_m, path[2].position_enu_m, b);
  for (int k = 0; k < 20; ++k) {
    EXPECT_EQ(map::segment_collision(inside, arc.point(k / 20.0), arc.point((k + 1) / 20.0), robot),
              map::CollisionStatus::kFree);
  }
  GviConfig c;
  c.corner_arc_tolerance_m = -0.1;
  EXPECT_FALSE(validate(c).ok());
  // After corner cutting a viewpoint is two cut points: the viewpoint modes are refused with it.
  c = GviConfig{};
  c.corner_arc_tolerance_m = 0.1;
  c.corner_cut_m = 0.1;
  c.corner_arc_visits = VisitArcs::kKeep;
  ASSERT_FALSE(validate(c).ok());
  EXPECT_NE(validate(c).error().message.find("corner_arc_visits"), std::string::npos);
  c.corner_arc_visits = VisitArcs::kWiden;
  EXPECT_TRUE(validate(c).ok());
}

TEST(GviPlan, RelocationSwapsAVisitForANearerOneThatSeesItsOwnShareAndDropsOneLeftWithNone) {
  // Visits v0, v1, v3 from the robot at (−1, 0, 0). v1 is a detour to (5, 5, 0) for element 2 alone; v2, on the
  // way at (1, 0, 0), sees 2 (and 3): v1 gives way to it. Then v3 sees nothing no other visit does: dropped.
  CoverSets sets;
  sets.element_count = 4;
  sets.add_set(std::vector<std::uint32_t>{0, 1});
  sets.add_set(std::vector<std::uint32_t>{2});
  sets.add_set(std::vector<std::uint32_t>{2, 3});
  sets.add_set(std::vector<std::uint32_t>{3});
  std::vector<Viewpoint> vps(4);
  vps[0].position_enu_m = {0, 0, 0};
  vps[1].position_enu_m = {5, 5, 0};
  vps[2].position_enu_m = {1, 0, 0};
  vps[3].position_enu_m = {2, 0, 0};
  std::vector<std::uint8_t> active(4, 1);
  const std::vector<std::int32_t> tour{0, 1, 3};
  RelocationStats stats;
  EXPECT_EQ(relocate_viewpoints(sets, vps, active, tour, {-1, 0, 0}, 2, stats), (std::vector<std::int32_t>{0, 2}));
  EXPECT_EQ(stats.swapped, 1);
  EXPECT_EQ(stats.dropped, 1);
  EXPECT_LT(stats.detour_after_m, stats.detour_before_m);
  // A candidate the robot cannot reach is never taken; without passes, nothing moves.
  active[2] = 0;
  RelocationStats none;
  EXPECT_EQ(relocate_viewpoints(sets, vps, active, tour, {-1, 0, 0}, 2, none), tour);
  EXPECT_EQ(none.swapped + none.dropped, 0);
  active[2] = 1;
  EXPECT_EQ(relocate_viewpoints(sets, vps, active, tour, {-1, 0, 0}, 0, none), tour);
  // An entry that is no viewpoint is dropped, never read; the stats are the last call's alone.
  const std::vector<std::int32_t> bad{0, -1, 7, 1, 3};
  RelocationStats again;
  EXPECT_EQ(relocate_viewpoints(sets, vps, active, bad, {-1, 0, 0}, 2, again), (std::vector<std::int32_t>{0, 2}));
  EXPECT_EQ(again.swapped, 1);
  EXPECT_EQ(relocate_viewpoints(sets, vps, active, bad, {-1, 0, 0}, 2, again), (std::vector<std::int32_t>{0, 2}));
  EXPECT_EQ(again.swapped, 1);
  GviConfig both;
  both.relocate_passes = 1;
  both.prune_seen_from_path = true;
  ASSERT_FALSE(validate(both).ok());
  EXPECT_NE(validate(both).error().message.find("relocate_passes"), std::string::npos);
}

TEST(GviPlan, RelocatedPlansSeeWhatThePlainPlanSees) {
  // The room: the relocated selection still sees every element the greedy's visits saw (perhaps more), and
  // its straight-line detours are no longer.
  GviConfig c = test::room_gvi_config();
  const RoomPlan plain = plan_room(c);
  c.relocate_passes = 3;
  const RoomPlan moved = plan_room(c);
  ASSERT_GT(plain.plan.stats.selected, 5U);
  const auto seen = [](const RoomPlan& r) {
    std::set<std::uint32_t> elements;
    for (const std::int32_t v : r.plan.visit_viewpoints) {
      for (const std::uint32_t e : r.planner.gain_sets().set(static_cast<std::size_t>(v))) elements.insert(e);
    }
    return elements;
  };
  const std::set<std::uint32_t> before = seen(plain);
  const std::set<std::uint32_t> after = seen(moved);
  EXPECT_TRUE(std::includes(after.begin(), after.end(), before.begin(), before.end()));
  EXPECT_LE(moved.plan.stats.selected, plain.plan.stats.selected);
  EXPECT_LE(moved.plan.stats.relocation.detour_after_m, moved.plan.stats.relocation.detour_before_m);
  EXPECT_GT(moved.plan.stats.relocation.swapped + moved.plan.stats.relocation.dropped, 0);
}

TEST(GviPlan, AfterSeeingFromTheSelectionNoViewpointGainsMinGain) {
  const GviConfig c = test::room_gvi_config();
  RoomPlan r = plan_room(c);
  ASSERT_GT(r.plan.stats.coverable_voxels, 500U);
  EXPECT_GE(r.plan.stats.covered_voxels, r.plan.stats.coverable_voxels * 95 / 100);
  // Let the camera see from every selected viewpoint, then ask every reachable viewpoint again.
  map::CameraModel within_delta = r.rays.model();
  within_delta.max_range_m = c.delta_max_m;
  auto seeing = map::CameraRays::create(within_delta);
  ASSERT_TRUE(seeing.ok());
  for (const std::int32_t i : r.plan.visit_viewpoints) {
    const Viewpoint& vp = r.planner.viewpoints()[static_cast<std::size_t>(i)];
    map::update_camera_coverage(r.map, *seeing,
                                Pose::from_position_yaw(vp.position_enu_m, vp.yaw_rad).compose(c.body_to_camera));
  }
  map::VoxelSet scratch(r.map.voxel_count(), r.rays.directions_camera().size());
  const map::Aabb box = inspection_box(kRoom, c);
  for (std::size_t i = 0; i < r.planner.viewpoints().size(); ++i) {
    if (r.planner.reachable()[i] == 0) continue;
    const Viewpoint& vp = r.planner.viewpoints()[i];
    map::visual_gain(r.map, r.rays, Pose::from_position_yaw(vp.position_enu_m, vp.yaw_rad).compose(c.body_to_camera),
                     c.delta_max_m, test::all_but_floor(), scratch);
    std::uint32_t in_box = 0;
    for (const map::VoxelIndex v : scratch.indices()) in_box += box.contains(r.map.grid().center_of(v)) ? 1U : 0U;
    EXPECT_LT(in_box, c.min_gain_voxels) << "viewpoint " << i;
  }
  // A re-plan on the map seen this way has nothing left to do.
  auto again = r.planner.plan(r.map, r.rays, test::all_but_floor(), kRoom, {1.0, 1.0, 1.2});
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->stats.selected, 0U);
  EXPECT_TRUE(again->path.empty());
}

TEST(GviPlan, TheFloorIsNotInVcAndGainsStayInTheBox) {
  const RoomPlan r = plan_room(test::room_gvi_config());
  const map::Aabb box = inspection_box(kRoom, r.planner.config());
  ASSERT_FALSE(r.planner.gain_voxels().empty());
  for (const map::VoxelIndex v : r.planner.gain_voxels()) {
    const Eigen::Vector3d p = r.map.grid().center_of(v);
    EXPECT_GT(p.z(), 0.1);
    EXPECT_TRUE(box.contains(p));
    EXPECT_EQ(r.map.occupancy(v), map::Occupancy::kOccupied);
  }
}

TEST(GviPlan, SameSeedSamePlanBitForBit) {
  const GviConfig c = test::room_gvi_config();
  const RoomPlan a = plan_room(c);
  const RoomPlan b = plan_room(c);
  ASSERT_EQ(a.plan.path.size(), b.plan.path.size());
  for (std::size_t i = 0; i < a.plan.path.size(); ++i) {
    EXPECT_EQ(a.plan.path[i].position_enu_m, b.plan.path[i].position_enu_m);
    EXPECT_EQ(a.plan.path[i].yaw_rad, b.plan.path[i].yaw_rad);
  }
  EXPECT_EQ(a.plan.visit_viewpoints, b.plan.visit_viewpoints);
}

// A TaskRunner on plain threads, started per run (the mission's is the rt worker pool).
class ThreadRunner final : public map::TaskRunner {
 public:
  explicit ThreadRunner(std::size_t threads) : threads_(threads) {}
  [[nodiscard]] std::size_t concurrency() const override { return threads_; }
  void run(std::size_t count, TaskFn fn, void* context) override {
    ++runs;
    std::vector<std::thread> workers;
    for (std::size_t i = 0; i < count; ++i) workers.emplace_back([=] { fn(context, i); });
    for (std::thread& t : workers) t.join();
  }
  int runs = 0;

 private:
  std::size_t threads_;
};

TEST(GviPlan, GainsOnSeveralWorkersAreTheOneThreadGainsElementForElement) {
  GviConfig c = test::room_gvi_config();
  c.yaws_per_point = 4;  // several headings per point: more sets, more for the split to get wrong
  const RoomPlan one = plan_room(c);
  map::VoxelMap m = make_map(room_config(kRes));
  test::map_scene::BoxWorld w = room_world();
  w.obstacles.push_back({{1.8, 1.8, 0.0}, {2.2, 2.2, 3.0}});  // plan_room's pillar
  paint_world(m, w);
  const map::CameraRays rays = test::coarse_camera();
  for (const std::size_t threads : {2U, 3U}) {
    auto planner = GviPlanner::create(m.grid(), kRoom.size_m(), rays.directions_camera().size(), c);
    ASSERT_TRUE(planner.ok());
    ThreadRunner runner(threads);
    planner->set_task_runner(&runner);
    auto plan = planner->plan(m, rays, test::all_but_floor(), kRoom, {1.0, 1.0, 1.2});
    ASSERT_TRUE(plan.ok()) << plan.error().message;
    EXPECT_EQ(runner.runs, 1) << "line 4 went to the workers";
    const CoverSets& a = one.planner.gain_sets();
    const CoverSets& b = planner->gain_sets();
    ASSERT_EQ(a.set_count(), b.set_count());
    EXPECT_EQ(a.element_count, b.element_count);
    EXPECT_EQ(a.offsets, b.offsets);
    EXPECT_EQ(a.elements, b.elements);
    EXPECT_EQ(one.planner.gain_voxels(), planner->gain_voxels());
    EXPECT_EQ(one.plan.visit_viewpoints, plan->visit_viewpoints);
    EXPECT_EQ(one.plan.stats.covered_voxels, plan->stats.covered_voxels);
  }
}

TEST(GviPlan, ViewpointsTheLegsAlreadySeeAreDroppedAndTheRestStillVisited) {
  GviConfig c = test::room_gvi_config();
  c.stop_at_viewpoints = false;
  c.yaw_rate_radps = 0.7;
  c.yaws_per_point = 4;
  const RoomPlan full = plan_room(c);
  c.prune_seen_from_path = true;
  const RoomPlan pruned = plan_room(c);
  const GviStats& s = pruned.plan.stats;
  EXPECT_EQ(full.plan.stats.pruned_by_path, 0U);
  EXPECT_GT(s.path_samples, 0U);
  EXPECT_GT(s.pruned_by_path, 0U) << "the room's tour flies past viewpoints it does not need";
  EXPECT_EQ(s.selected + s.pruned_by_path, full.plan.stats.selected);
  EXPECT_EQ(pruned.plan.visit_viewpoints.size(), s.selected);
  EXPECT_GE(s.selected, full.plan.stats.selected / 2) << "most viewpoints are still needed";
  // Every viewpoint still flown was in the full selection, each once.
  const std::set<std::int32_t> chosen(full.plan.visit_viewpoints.begin(), full.plan.visit_viewpoints.end());
  const std::set<std::int32_t> kept(pruned.plan.visit_viewpoints.begin(), pruned.plan.visit_viewpoints.end());
  EXPECT_EQ(kept.size(), pruned.plan.visit_viewpoints.size());
  for (const std::int32_t vp : kept) EXPECT_EQ(chosen.count(vp), 1U) << vp;
  // The path still visits each kept viewpoint at its waypoint.
  ASSERT_EQ(pruned.plan.visit_waypoints.size(), pruned.plan.visit_viewpoints.size());
  for (std::size_t k = 0; k < pruned.plan.visit_viewpoints.size(); ++k) {
    const Viewpoint& vp = pruned.planner.viewpoints()[static_cast<std::size_t>(pruned.plan.visit_viewpoints[k])];
    EXPECT_EQ(pruned.plan.path[pruned.plan.visit_waypoints[k]].position_enu_m, vp.position_enu_m);
  }
  EXPECT_LT(path_length_m(pruned.plan.path), path_length_m(full.plan.path));
  // Deterministic, like the rest of the plan.
  const RoomPlan again = plan_room(c);
  EXPECT_EQ(again.plan.visit_viewpoints, pruned.plan.visit_viewpoints);
}

TEST(GviPlan, TspOrderIsShorterThanTheGreedySelectionOrder) {
  const RoomPlan r = plan_room(test::room_gvi_config());
  const GviPlan& p = r.plan;
  std::vector<tsp::Node> selection_order(p.order.selected.size());
  for (std::size_t i = 0; i < selection_order.size(); ++i) selection_order[i] = static_cast<tsp::Node>(i);
  EXPECT_LT(p.order.cost_m, tsp::open_path_cost(p.order.costs_m, selection_order));
}

TEST(GviPlan, FlyThroughViewpointsKeepTheirYawAndEachLegHasTimeToTurn) {
  GviConfig c = test::room_gvi_config();
  c.stop_at_viewpoints = false;
  c.yaw_rate_radps = 0.5;
  c.nominal_speed_mps = 1.0;
  c.yaws_per_point = 2;
  const RoomPlan r = plan_room(c);
  const GviPlan& p = r.plan;
  ASSERT_GT(p.visit_viewpoints.size(), 5U);
  ASSERT_EQ(p.visit_waypoints.size(), p.visit_viewpoints.size());
  ASSERT_EQ(p.visit_waypoints.back(), p.path.size() - 1);
  std::size_t stops = 0;
  std::size_t flown_through = 0;
  std::size_t leg_start = 1;
  for (std::size_t k = 0; k < p.visit_viewpoints.size(); ++k) {
    const Viewpoint& vp = r.planner.viewpoints()[static_cast<std::size_t>(p.visit_viewpoints[k])];
    const std::size_t end = p.visit_waypoints[k];
    ASSERT_GE(end, leg_start);
    const Waypoint& at = p.path[end];
    EXPECT_EQ(at.position_enu_m, vp.position_enu_m);
    double leg_m = 0.0;
    for (std::size_t i = leg_start; i <= end; ++i) {
      leg_m += (p.path[i].position_enu_m - p.path[i - 1].position_enu_m).norm();
      EXPECT_EQ(p.path[i].yaw_mode, YawMode::kFixed);
      EXPECT_EQ(p.path[i].yaw_rad, vp.yaw_rad);  // the whole leg turns towards the viewpoint's heading
      EXPECT_EQ(p.path[i].max_speed_mps, at.max_speed_mps);
      EXPECT_EQ(p.path[i].stop, i == end && at.stop);
    }
    if (at.stop) {
      ++stops;
    } else {
      ++flown_through;
      // At the leg's speed cap (0 = nominal) the turn from the previous heading is done on arrival.
      const Viewpoint& before = r.planner.viewpoints()[static_cast<std::size_t>(p.visit_viewpoints[k - 1])];
      const double v = at.max_speed_mps > 0.0 ? at.max_speed_mps : c.nominal_speed_mps;
      EXPECT_LE(v, c.nominal_speed_mps);
      EXPECT_GE(leg_m / v + 1e-9, angle_between(vp.yaw_rad, before.yaw_rad) / c.yaw_rate_radps) << "leg " << k;
    }
    leg_start = end + 1;
  }
  EXPECT_TRUE(p.path[p.visit_waypoints.front()].stop);  // the first viewpoint is a stop (start heading unknown)
  EXPECT_TRUE(p.path.back().stop);                      // the last viewpoint is always a stop
  EXPECT_GT(flown_through, stops);
}

TEST(GviPlan, YawAwareOrderCostsTheLongerOfFlyingAndTurning) {
  GviConfig c = test::room_gvi_config();
  c.yaw_rate_radps = 0.5;
  c.nominal_speed_mps = 0.8;
  c.yaws_per_point = 2;
  const RoomPlan r = plan_room(c);
  const VisitOrder& o = r.plan.order;
  ASSERT_GT(o.selected.size(), 5U);
  for (std::size_t i = 0; i < o.selected.size(); ++i) {
    for (std::size_t j = 0; j < o.selected.size(); ++j) {
      if (i == j) continue;
      double turn_s = 0.0;
      if (o.node_viewpoints[i] >= 0 && o.node_viewpoints[j] >= 0) {
        turn_s = angle_between(r.planner.viewpoints()[static_cast<std::size_t>(o.node_viewpoints[i])].yaw_rad,
                               r.planner.viewpoints()[static_cast<std::size_t>(o.node_viewpoints[j])].yaw_rad) /
                 c.yaw_rate_radps;
      }
      EXPECT_DOUBLE_EQ(o.tsp_costs(i, j), std::max(o.costs_m(i, j) / c.nominal_speed_mps, turn_s));
    }
  }
  EXPECT_DOUBLE_EQ(o.tsp_cost, tsp::open_path_cost(o.tsp_costs, o.order));
  EXPECT_DOUBLE_EQ(o.cost_m, tsp::open_path_cost(o.costs_m, o.order));
  // Against the distance order of the same selection, priced the same way: no slower.
  GviConfig by_distance = c;
  by_distance.yaw_rate_radps = 0.0;
  const RoomPlan d = plan_room(by_distance);
  ASSERT_EQ(d.plan.order.selected, o.selected);
  EXPECT_LE(o.tsp_cost, tsp::open_path_cost(o.tsp_costs, d.plan.order.order) + 1e-9);
}

TEST(GviPlan, SurfacesAboveTheHeightCapStillCountInTheGains) {
  GviConfig c = test::room_gvi_config();
  c.max_height_m = 1.6;
  const RoomPlan r = plan_room(c);
  ASSERT_GT(r.plan.stats.selected, 0U);
  std::size_t above = 0;
  for (const map::VoxelIndex v : r.planner.gain_voxels()) above += r.map.grid().center_of(v).z() > 1.6 ? 1U : 0U;
  EXPECT_GT(above, 100U);  // the walls up to ≈ 1.6 + δ_max·sin 32°
  for (const Waypoint& w : r.plan.path) {
    if (&w != &r.plan.path.front()) {
      EXPECT_LE(w.position_enu_m.z(), 1.6);
    }
  }
}

TEST(GviPlan, GainDistanceMarginKeepsVoxelsSeenNearDeltaMaxInTheResidual) {
  GviConfig c = test::room_gvi_config();
  RoomPlan r = plan_room(c);
  // The camera sees from every selected viewpoint, recording each voxel's distance.
  map::CameraModel within_delta = r.rays.model();
  within_delta.max_range_m = c.delta_max_m;
  auto seeing = map::CameraRays::create(within_delta);
  ASSERT_TRUE(seeing.ok());
  for (const std::int32_t i : r.plan.visit_viewpoints) {
    const Viewpoint& vp = r.planner.viewpoints()[static_cast<std::size_t>(i)];
    map::update_camera_coverage(r.map, *seeing,
                                Pose::from_position_yaw(vp.position_enu_m, vp.yaw_rad).compose(c.body_to_camera));
  }
  const auto plain = r.planner.plan(r.map, r.rays, test::all_but_floor(), kRoom, {1.0, 1.0, 1.2});
  ASSERT_TRUE(plain.ok());
  c.gain_distance_margin_m = 0.2;
  auto margin_planner = GviPlanner::create(r.map.grid(), kRoom.size_m(), r.rays.directions_camera().size(), c);
  ASSERT_TRUE(margin_planner.ok());
  const auto with_margin = margin_planner->plan(r.map, r.rays, test::all_but_floor(), kRoom, {1.0, 1.0, 1.2});
  ASSERT_TRUE(with_margin.ok());
  // Voxels seen only from between δ_max − 0.2 and δ_max are still to do with the margin.
  EXPECT_GT(with_margin->stats.coverable_voxels, plain->stats.coverable_voxels + 20);
  for (const map::VoxelIndex v : margin_planner->gain_voxels()) {
    EXPECT_TRUE(r.map.view_distance_mm(v) == map::VoxelMap::kUnseenMm ||
                r.map.view_distance_mm(v) > 1000.0 * (c.delta_max_m - c.gain_distance_margin_m));
  }
}

TEST(GviPlan, RefusesBadInputsWithAReason) {
  GviConfig c = test::room_gvi_config();
  c.grid_spacing_m = 0.0;
  const Status bad = validate(c);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().message, "gvi.grid_spacing_m must be > 0, got 0");
  c = test::room_gvi_config();
  c.delta_max_m = 0.4;
  EXPECT_NE(validate(c).error().message.find("gvi.delta_max_m"), std::string::npos);
  c = test::room_gvi_config();
  c.gain_distance_margin_m = c.delta_max_m;
  EXPECT_NE(validate(c).error().message.find("gvi.gain_distance_margin_m"), std::string::npos);
  c = test::room_gvi_config();
  c.yaw_rate_radps = -1.0;
  EXPECT_NE(validate(c).error().message.find("gvi.yaw_rate_radps"), std::string::npos);
  c = test::room_gvi_config();
  c.order_accel_mps2 = NAN;
  EXPECT_NE(validate(c).error().message.find("gvi.order_accel_mps2"), std::string::npos);
  c = test::room_gvi_config();
  c.order_distance_weight = -0.5;
  EXPECT_NE(validate(c).error().message.find("gvi.order_distance_weight"), std::string::npos);

  map::VoxelMap m = make_map(room_config(kRes));
  paint_world(m, room_world());
  const map::CameraRays rays = test::coarse_camera();
  auto planner = GviPlanner::create(m.grid(), kRoom.size_m(), rays.directions_camera().size(), test::room_gvi_config());
  ASSERT_TRUE(planner.ok());
  const auto nan_robot = planner->plan(m, rays, {}, kRoom, {NAN, 1.0, 1.0});
  ASSERT_FALSE(nan_robot.ok());
  EXPECT_NE(nan_robot.error().message.find("robot position"), std::string::npos);
  const auto in_wall = planner->plan(m, rays, {}, kRoom, {0.05, 2.0, 1.5});
  ASSERT_FALSE(in_wall.ok());
  EXPECT_NE(in_wall.error().message.find("cannot be joined"), std::string::npos);
  const auto huge = planner->plan(m, rays, {}, {{-5.0, -5.0, 0.0}, {9.0, 9.0, 3.0}}, {1.0, 1.0, 1.2});
  ASSERT_FALSE(huge.ok());
  EXPECT_NE(huge.error().message.find("larger than"), std::string::npos);
}

TEST(GviPlan, LegFlyingTimeIsDistanceOverSpeedOrARestToRestTrapezoid) {
  GviConfig c;
  c.nominal_speed_mps = 1.0;
  EXPECT_DOUBLE_EQ(leg_flying_time_s(0.7, c), 0.7);  // no acceleration given: d / v
  c.order_accel_mps2 = 2.0;
  // Short leg: a triangle, 2·√(d/a) (never reaches 1 m/s: v²/a = 0.5 m).
  EXPECT_NEAR(leg_flying_time_s(0.32, c), 2.0 * std::sqrt(0.16), 1e-12);
  // Long leg: accelerate 0.5 s, cruise, brake 0.5 s: d/v + v/a.
  EXPECT_NEAR(leg_flying_time_s(3.0, c), 3.5, 1e-12);
  // Continuous where the triangle becomes a trapezoid, and never faster than cruising the whole leg.
  EXPECT_NEAR(leg_flying_time_s(0.5 - 1e-9, c), leg_flying_time_s(0.5, c), 1e-6);
  for (double d = 0.05; d < 4.0; d += 0.05) EXPECT_GT(leg_flying_time_s(d, c), d / c.nominal_speed_mps);
}

}  // namespace
}  // namespace ballast::mission

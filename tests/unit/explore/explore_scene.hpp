#pragma once
// Scenes for the exploration tests: box rooms with box obstacles (tests/unit/map/box_world.hpp), painted as
// fully known maps or explored with exact synthetic scans, and an independent clearance check of a polyline.
#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Core>

#include "core/geometry.hpp"
#include "mission/map/queries.hpp"
#include "mission/map/voxel_map.hpp"
#include "unit/map/box_world.hpp"
#include "unit/map/map_test_util.hpp"

namespace ballast::test::explore {

using map_scene::BoxWorld;

/// A 4.0 × 3.5 × 3.0 m room (the sim18 compartment size) off the voxel lattice, with a 0.6 × 0.6 m pillar from
/// floor to ceiling that shadows part of the room from any single viewpoint.
inline BoxWorld pillar_room() {
  BoxWorld w;
  w.room = {{0.013, 0.027, 0.011}, {4.013, 3.527, 3.011}};
  w.obstacles.push_back({{2.6, 1.4, 0.0}, {3.2, 2.0, 3.1}});
  return w;
}

inline map::MapConfig room_map_config(const BoxWorld& world, double resolution_m, double margin_m = 0.4) {
  map::MapConfig c;
  c.bounds_world = world.room;
  c.margin_m = margin_m;
  c.resolution_m = resolution_m;
  c.max_range_m = 20.0;
  c.max_points_per_scan = 64 * 1024;
  return c;
}

/// Voxels whose centre is inside the room and outside every obstacle: what exploring the room should make known.
inline std::vector<map::VoxelIndex> room_voxels(const map::VoxelMap& m, const BoxWorld& world) {
  std::vector<map::VoxelIndex> out;
  for (map::VoxelIndex v = 0; v < m.voxel_count(); ++v) {
    const Eigen::Vector3d c = m.grid().center_of(v);
    bool inside = world.room.contains(c);
    for (const auto& o : world.obstacles) inside = inside && !o.contains(c);
    if (inside) out.push_back(v);
  }
  return out;
}

inline double known_share(const map::VoxelMap& m, const std::vector<map::VoxelIndex>& voxels) {
  std::size_t known = 0;
  for (const map::VoxelIndex v : voxels) known += m.occupancy(v) != map::Occupancy::kUnknown ? 1U : 0U;
  return voxels.empty() ? 0.0 : static_cast<double>(known) / static_cast<double>(voxels.size());
}

/// An OS0-like scanner: 32 rings over 90° × 256 columns, mounted 0.1 m above the body origin.
struct Scanner {
  std::vector<Eigen::Vector3f> dirs = map_scene::beam_directions(map_scene::uniform_altitudes_deg(32, 90.0), {}, 256);
  Pose body_to_lidar{{0.0, 0.0, 0.1}, Eigen::Quaterniond::Identity()};
  std::vector<Eigen::Vector3f> points;

  void scan(map::VoxelMap& m, const BoxWorld& world, const Eigen::Vector3d& body_position, double yaw_rad = 0.0) {
    const Pose sensor = Pose::from_position_yaw(body_position, yaw_rad).compose(body_to_lidar);
    world.scan(sensor, dirs, 100.0, points);
    m.integrate_points(points, sensor, 0);
  }
};

/// Independent of map::segment_collision: samples the polyline every quarter voxel and checks, voxel by voxel, that
/// the robot box (with its margin) overlaps no voxel that is occupied or unknown. Returns false at the first one.
inline bool polyline_clear_by_sampling(const map::VoxelMap& m, const map::RobotBox& robot,
                                       const std::vector<Eigen::Vector3d>& polyline) {
  const double r = m.grid().resolution_m();
  const Eigen::Vector3d h = robot.half_extents_m();
  auto box_clear = [&](const Eigen::Vector3d& c) {
    const Eigen::Vector3d lo = c - h, hi = c + h;
    const map::Aabb lattice = m.grid().bounds();
    if ((lo.array() < lattice.min_m.array()).any() || (hi.array() > lattice.max_m.array()).any()) return false;
    // Candidates: a generous index window (one voxel more on each side), then the exact overlap test per voxel.
    const Eigen::Vector3d g0 = m.grid().to_grid(lo), g1 = m.grid().to_grid(hi);
    for (int z = static_cast<int>(std::floor(g0.z())) - 1; z <= static_cast<int>(std::floor(g1.z())) + 1; ++z) {
      for (int y = static_cast<int>(std::floor(g0.y())) - 1; y <= static_cast<int>(std::floor(g1.y())) + 1; ++y) {
        for (int x = static_cast<int>(std::floor(g0.x())) - 1; x <= static_cast<int>(std::floor(g1.x())) + 1; ++x) {
          const map::Index3 i{x, y, z};
          const Eigen::Vector3d vc = m.grid().center_of(i);
          // Positive-volume overlap of the voxel cube and the box.
          const bool overlaps =
              ((vc.array() - 0.5 * r) < hi.array()).all() && ((vc.array() + 0.5 * r) > lo.array()).all();
          if (overlaps && m.occupancy(i) != map::Occupancy::kFree) return false;
        }
      }
    }
    return true;
  };
  if (polyline.size() == 1) return box_clear(polyline[0]);
  for (std::size_t i = 1; i < polyline.size(); ++i) {
    const Eigen::Vector3d d = polyline[i] - polyline[i - 1];
    const int n = std::max(1, static_cast<int>(std::ceil(d.norm() / (0.25 * r))));
    for (int k = 0; k <= n; ++k) {
      if (!box_clear(polyline[i - 1] + d * (static_cast<double>(k) / n))) return false;
    }
  }
  return true;
}

}  // namespace ballast::test::explore

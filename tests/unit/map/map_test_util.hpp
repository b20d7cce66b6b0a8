#pragma once
// Shared set-up for the map tests: maps over the test compartment and quick scans of it.
#include <vector>

#include <gtest/gtest.h>

#include "mission/map/voxel_map.hpp"
#include "unit/map/box_world.hpp"

namespace ballast::test {

inline map::MapConfig compartment_config(double resolution_m, double margin_m = 0.2) {
  map::MapConfig c;
  c.bounds_world = map_scene::compartment().room;
  c.margin_m = margin_m;
  c.resolution_m = resolution_m;
  c.max_range_m = 20.0;
  return c;
}

inline map::VoxelMap make_map(const map::MapConfig& config) {
  auto m = map::VoxelMap::create(config);
  if (!m.ok()) ADD_FAILURE() << m.error().message;
  return std::move(m).value();
}

/// A small OS0-like scan (rings × columns over 90°) of `world` from `pose`, points in the sensor frame.
inline std::vector<Eigen::Vector3f> quick_scan(const map_scene::BoxWorld& world, const Pose& pose,
                                               std::size_t rings = 32, std::size_t columns = 256) {
  const auto dirs = map_scene::beam_directions(map_scene::uniform_altitudes_deg(rings, 90.0), {}, columns);
  std::vector<Eigen::Vector3f> pts;
  world.scan(pose, dirs, 100.0, pts);
  return pts;
}

}  // namespace ballast::test

namespace ballast::test {

/// Paints a known map of `world`: voxels whose centre lies in the room and in no obstacle are free, all the
/// others occupied (solid walls out to the lattice edge).
inline void paint_world(map::VoxelMap& m, const map_scene::BoxWorld& world) {
  for (map::VoxelIndex v = 0; v < m.voxel_count(); ++v) {
    const Eigen::Vector3d c = m.grid().center_of(v);
    bool free = world.room.contains(c);
    for (const auto& o : world.obstacles) free = free && !o.contains(c);
    m.set_log_odds(v, free ? m.clamp_min_log_odds() : m.clamp_max_log_odds());
  }
}

/// A map of the room [0, 4] × [0, 4] × [0, 3] m (lattice margin 0.3 m) at `resolution_m`.
inline map::MapConfig room_config(double resolution_m) {
  map::MapConfig c;
  c.bounds_world = {{0.0, 0.0, 0.0}, {4.0, 4.0, 3.0}};
  c.margin_m = 0.3;
  c.resolution_m = resolution_m;
  return c;
}
inline map_scene::BoxWorld room_world() { return {{{0.0, 0.0, 0.0}, {4.0, 4.0, 3.0}}, {}}; }

}  // namespace ballast::test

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

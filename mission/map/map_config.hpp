#pragma once
// Configuration of the voxel map (DESIGN §1, §7). Every field carries its unit and meaning; validate()
// names the field and the reason for a bad value, so the configuration loader (src/config) can report
// file:line:key around it.
#include <cstddef>
#include <cstdint>

#include "core/result.hpp"
#include "mission/map/grid.hpp"

namespace ballast::map {

/// OctoMap's occupancy model (Hornung et al., "OctoMap", Autonomous Robots 2013, §III-C), with OctoMap's
/// defaults (OccupancyOcTreeBase: hit 0.7, miss 0.4, clamping 0.1192/0.971, threshold 0.5; the issue rounds the
/// clamping to 0.12/0.97). Probabilities; the map works in float log-odds like OcTreeNode.
struct OccupancyModel {
  double prob_hit = 0.7;             ///< (0.5, 1): update for a voxel holding a LiDAR return
  double prob_miss = 0.4;            ///< (0, 0.5): update for a voxel a ray passed through
  double clamp_min = 0.12;           ///< (0, threshold): lowest probability a voxel can hold
  double clamp_max = 0.97;           ///< (threshold, 1): highest probability a voxel can hold
  double occupancy_threshold = 0.5;  ///< occupied when probability >= threshold (OctoMap's isNodeOccupied)
};

struct MapConfig {
  /// Region to cover, world frame (ENU, m): the compartment priors' bounding box. `margin_m` is added.
  Aabb bounds_world;
  double margin_m = 0.5;       ///< >= 0: added on every side of bounds_world
  double resolution_m = 0.05;  ///< > 0: voxel edge r_v (DESIGN §1); 0.05 and 0.1 are the tested values
  OccupancyModel occupancy;
  /// LiDAR integration. A return farther than max_range_m carves free space to max_range_m and marks no
  /// voxel occupied (OctoMap's insertPointCloud maxrange semantics).
  double max_range_m = 20.0;  ///< > 0
  double min_range_m = 0.0;   ///< [0, max_range_m): closer returns are dropped (propellers, frame)
  /// No-return pixels (NaN point) carve free space to this range along their beam when the beam directions
  /// are given (VoxelMap::integrate_scan). 0 disables carving for no-returns.
  double no_return_carve_range_m = 0.0;  ///< [0, max_range_m]
  /// Largest scan, in points (rings × columns: OS0-128 at 2048 columns is 262144). Larger scans are refused.
  std::size_t max_points_per_scan = 262'144;  ///< > 0
  /// Refuse maps larger than this (memory guard): 11 bytes per voxel (VoxelMap::kBytesPerVoxel).
  std::size_t max_voxels = 200'000'000;
  /// > 0: a voxel that has held this many LiDAR returns stays an obstacle for the collision queries
  /// (VoxelMap::kStateHeld) whatever its occupancy later. A structure thinner than a voxel — a 10 mm stiffener, a
  /// bulb's lower edge — returns points every scan, but the rays passing beside it outnumber them and OctoMap's
  /// update frees the voxel; a plan then runs through it. 0 = off (collision by occupancy alone).
  std::uint32_t hold_after_returns = 0;
};

/// Ok, or the first bad field with its value and the rule it breaks ("map.resolution_m must be > 0, got 0").
Status validate(const MapConfig& config);

/// The bounding box of a set of boxes (e.g. the compartment priors of a blueprint). Empty input → empty box.
Aabb bounding_box(const Aabb* boxes, std::size_t count);

}  // namespace ballast::map

#pragma once
// Shared set-up for the GVI unit tests: fully known maps painted from box worlds (tests/unit/map), a coarse
// camera model and a planner configuration that keeps each test well under a second.
#include <cmath>

#include <gtest/gtest.h>

#include "mission/inspect/gvi_planner.hpp"
#include "mission/map/esdf.hpp"
#include "mission/map/queries.hpp"
#include "mission/map/sensor_models.hpp"
#include "unit/map/map_test_util.hpp"

namespace ballast::test {

/// The camera of DESIGN §1 (85° × 64°), one ray every 16 px: 45 × 34 rays.
inline map::CameraRays coarse_camera(double max_range_m = 2.25) {
  map::CameraModel model;
  model.pixel_step_px = 16;
  model.max_range_m = max_range_m;
  auto rays = map::CameraRays::create(model);
  if (!rays.ok()) ADD_FAILURE() << rays.error().message;
  return std::move(rays).value();
}

/// GVI settings for the 4 × 4 × 3 m test room at 0.1 m voxels.
inline mission::GviConfig room_gvi_config() {
  mission::GviConfig c;
  c.grid_spacing_m = 0.5;
  c.box_margin_m = 0.2;
  c.delta_min_m = 0.5;
  c.delta_max_m = 1.25;
  c.edge_range_m = 1.0;
  c.min_gain_voxels = 3;
  c.tsp_iterations = 300;
  c.body_to_camera.position = {0.12, 0.0, 0.0};
  return c;
}

/// V_C: everything but the floor band of a room whose floor is at z = 0.
inline map::SurfaceFilter all_but_floor(double floor_z_m = 0.0, double band_m = 0.1) {
  map::SurfaceFilter f;
  f.exclude_z_band(floor_z_m - 10.0, floor_z_m + band_m);
  return f;
}

/// Distance from `p` to the nearest occupied voxel centre, by brute force over the map.
inline double brute_force_clearance_m(const map::VoxelMap& m, const Eigen::Vector3d& p) {
  double best_sq = INFINITY;
  for (map::VoxelIndex v = 0; v < m.voxel_count(); ++v) {
    if (m.occupancy(v) != map::Occupancy::kOccupied) continue;
    best_sq = std::min(best_sq, (m.grid().center_of(v) - p).squaredNorm());
  }
  return std::sqrt(best_sq);
}

}  // namespace ballast::test

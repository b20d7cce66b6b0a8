#pragma once
// Mission-report metrics of the map (DESIGN §6, the paper's Table I):
//   V_E   known volume: known voxels × r³ (m³)
//   S     mapped surface: faces of occupied V_C voxels whose face-neighbour is free, × r² (m²). Counting only
//         faces towards free space measures the surface the LiDAR and the camera can actually reach; faces
//         towards unknown space (behind a wall) or towards another occupied voxel (inside a thick wall) are not
//         surface. Neighbours outside the map count as not free.
//   S_C   inspected surface: the faces of S on voxels the camera saw within δ_max (m²)
//   λ_C   S_C / S (0 when S = 0)
//   ϱ     LiDAR returns in the voxels carrying S, per m² of S (their point counts are reported too)
// V_C is the caller's SurfaceFilter (queries.hpp). O(voxels of the region); allocation-free.
#include <cstdint>

#include "mission/map/grid.hpp"
#include "mission/map/queries.hpp"
#include "mission/map/voxel_map.hpp"

namespace ballast::map {

struct SurfaceMetrics {
  double delta_max_m = 0.0;
  std::uint64_t known_voxels = 0;
  std::uint64_t free_voxels = 0;
  std::uint64_t occupied_voxels = 0;
  double known_volume_m3 = 0.0;       ///< V_E
  std::uint64_t surface_voxels = 0;   ///< occupied V_C voxels with at least one face on free space
  std::uint64_t surface_faces = 0;    ///< faces counted in S
  double mapped_surface_m2 = 0.0;     ///< S
  std::uint64_t inspected_faces = 0;  ///< faces counted in S_C
  double inspected_surface_m2 = 0.0;  ///< S_C
  double coverage_ratio = 0.0;        ///< λ_C in [0, 1]
  std::uint64_t surface_points = 0;   ///< LiDAR returns in the surface voxels
  double points_per_m2 = 0.0;         ///< ϱ
};

/// Metrics over `region` (map indices; the whole map when null).
SurfaceMetrics compute_surface_metrics(const VoxelMap& map, double delta_max_m, const SurfaceFilter& filter = {},
                                       const IndexBox* region = nullptr);

}  // namespace ballast::map

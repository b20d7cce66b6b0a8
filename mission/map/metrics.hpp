#pragma once
// Mission-report metrics of the map (DESIGN §6, the paper's Table I):
//   V_E   known volume: known voxels × r³ (m³)
//   S     mapped surface: faces of occupied V_C voxels whose face-neighbour is free, × r² (m²). Counting only
//         faces towards free space measures the surface the LiDAR and the camera can actually reach; faces
//         towards unknown space (behind a wall) or towards another occupied voxel (inside a thick wall) are not
//         surface. Neighbours outside the map count as not free.
//   S_C   inspected surface: the faces of S on voxels the camera saw within δ_max, and the faces of S whose free
//         neighbour across the face the camera saw within δ_max looking towards this face (seen_towards) (m²). The
//         camera marks only occupied voxels, so a seen free voxel held a surface when the camera saw it and the
//         LiDAR has cleared it since: a plate on a voxel boundary leaves its returns on both sides, and the rays to
//         the ones behind pass through (and free) the voxel in front, which the camera saw. Its mark stays on the
//         freed voxel; the voxel behind, now the surface, was hidden by it.
//   λ_C   S_C / S (0 when S = 0); coverage_ratio_own counts only the faces of voxels seen themselves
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
  /// Of S_C, the faces of voxels the camera saw themselves (not through a freed voxel in front), and their share
  /// of S (λ_C as it was counted before session 16).
  std::uint64_t inspected_faces_own = 0;
  double coverage_ratio_own = 0.0;
  std::uint64_t surface_points = 0;  ///< LiDAR returns in the surface voxels
  double points_per_m2 = 0.0;        ///< ϱ
};

/// Whether a camera ray entered voxel `seen` through its face k (0..5: −x, +x, −y, +y, −z, +z), so heading for the
/// voxel on its other side — the occupied voxel whose face-neighbour k `seen` is: that ray was looking at it. A
/// face mark needs the side range (CameraModel::side_range_m); the distance is checked apart.
inline bool seen_towards(const VoxelMap& map, VoxelIndex seen, std::uint32_t k) {
  return (map.seen_faces(seen) >> k & 1U) != 0;
}

/// The nearest the camera saw occupied voxel `i`'s surface from (mm, VoxelMap::kUnseenMm: never): its own mark,
/// or a free neighbour's that came through the face towards `i` (the surface it held then; S_C above). For the
/// coverage exports (coverage.ply, coverage.ot), so they colour what λ_C counts.
std::uint16_t surface_view_distance_mm(const VoxelMap& map, const Index3& i);

/// Metrics over `region` (map indices; the whole map when null).
SurfaceMetrics compute_surface_metrics(const VoxelMap& map, double delta_max_m, const SurfaceFilter& filter = {},
                                       const IndexBox* region = nullptr);

}  // namespace ballast::map

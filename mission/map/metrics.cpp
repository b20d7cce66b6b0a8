#include "mission/map/metrics.hpp"

#include <algorithm>

namespace ballast::map {

SurfaceMetrics compute_surface_metrics(const VoxelMap& map, double delta_max_m, const SurfaceFilter& filter,
                                       const IndexBox* region) {
  SurfaceMetrics m;
  m.delta_max_m = delta_max_m;
  const GridGeometry& g = map.grid();
  const IndexBox box = region != nullptr ? region->intersected(g.full_box()) : g.full_box();
  if (box.empty()) return m;
  const std::uint8_t* state = map.state_bytes().data();
  const Index3 dims = g.dims();
  const std::int64_t sy = g.stride_y();
  const std::int64_t sz = g.stride_z();
  const double delta_max_mm = delta_max_m * 1000.0;
  auto is_free = [&](std::int64_t v) { return (state[v] & 3U) == VoxelMap::kStateKnown; };
  auto seen_within = [&](std::int64_t v) {
    const std::uint16_t mm = map.view_distance_mm(static_cast<VoxelIndex>(v));
    return mm != VoxelMap::kUnseenMm && mm <= delta_max_mm;
  };
  for (std::int32_t z = box.min.z; z < box.max_exclusive.z; ++z) {
    for (std::int32_t y = box.min.y; y < box.max_exclusive.y; ++y) {
      const std::int64_t row = g.linear({0, y, z});
      for (std::int32_t x = box.min.x; x < box.max_exclusive.x; ++x) {
        const std::int64_t v = row + x;
        const std::uint8_t s = state[v];
        if ((s & VoxelMap::kStateKnown) == 0) continue;
        ++m.known_voxels;
        if ((s & VoxelMap::kStateOccupied) == 0) {
          ++m.free_voxels;
          continue;
        }
        ++m.occupied_voxels;
        const std::int64_t neighbour[6] = {x > 0 ? v - 1 : -1,  x + 1 < dims.x ? v + 1 : -1,
                                           y > 0 ? v - sy : -1, y + 1 < dims.y ? v + sy : -1,
                                           z > 0 ? v - sz : -1, z + 1 < dims.z ? v + sz : -1};
        std::uint32_t faces = 0;
        std::uint32_t faces_seen_in_front = 0;  // towards a freed voxel the camera saw looking this way (header)
        for (std::uint32_t k = 0; k < VoxelMap::kFaces; ++k) {
          const std::int64_t n = neighbour[k];
          if (n < 0 || !is_free(n)) continue;
          ++faces;
          faces_seen_in_front += seen_within(n) && seen_towards(map, static_cast<VoxelIndex>(n), k) ? 1U : 0U;
        }
        if (faces == 0 || !filter.accepts(g.center_of(Index3{x, y, z}))) continue;
        const auto vi = static_cast<VoxelIndex>(v);
        ++m.surface_voxels;
        m.surface_faces += faces;
        m.surface_points += map.point_count(vi);
        if (seen_within(v)) {
          m.inspected_faces += faces;
          m.inspected_faces_own += faces;
        } else {
          m.inspected_faces += faces_seen_in_front;
        }
      }
    }
  }
  const double r = g.resolution_m();
  m.known_volume_m3 = static_cast<double>(m.known_voxels) * r * r * r;
  m.mapped_surface_m2 = static_cast<double>(m.surface_faces) * r * r;
  m.inspected_surface_m2 = static_cast<double>(m.inspected_faces) * r * r;
  if (m.surface_faces > 0) {
    m.coverage_ratio = static_cast<double>(m.inspected_faces) / static_cast<double>(m.surface_faces);
    m.coverage_ratio_own = static_cast<double>(m.inspected_faces_own) / static_cast<double>(m.surface_faces);
    m.points_per_m2 = static_cast<double>(m.surface_points) / m.mapped_surface_m2;
  }
  return m;
}

std::uint16_t surface_view_distance_mm(const VoxelMap& map, const Index3& i) {
  std::uint16_t mm = map.view_distance_mm(map.grid().linear(i));
  const Index3 neighbour[6] = {{i.x - 1, i.y, i.z}, {i.x + 1, i.y, i.z}, {i.x, i.y - 1, i.z},
                               {i.x, i.y + 1, i.z}, {i.x, i.y, i.z - 1}, {i.x, i.y, i.z + 1}};
  for (std::uint32_t k = 0; k < VoxelMap::kFaces; ++k) {
    if (map.occupancy(neighbour[k]) != Occupancy::kFree) continue;  // outside the lattice reads kOutside
    const VoxelIndex n = map.grid().linear(neighbour[k]);
    if (seen_towards(map, n, k)) mm = std::min(mm, map.view_distance_mm(n));
  }
  return mm;
}

}  // namespace ballast::map

#include "mission/map/metrics.hpp"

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
        const std::uint32_t faces = (x > 0 && is_free(v - 1)) + (x + 1 < dims.x && is_free(v + 1)) +
                                    (y > 0 && is_free(v - sy)) + (y + 1 < dims.y && is_free(v + sy)) +
                                    (z > 0 && is_free(v - sz)) + (z + 1 < dims.z && is_free(v + sz));
        if (faces == 0 || !filter.accepts(g.center_of(Index3{x, y, z}))) continue;
        const auto vi = static_cast<VoxelIndex>(v);
        ++m.surface_voxels;
        m.surface_faces += faces;
        m.surface_points += map.point_count(vi);
        const std::uint16_t seen_mm = map.view_distance_mm(vi);
        if (seen_mm != VoxelMap::kUnseenMm && seen_mm <= delta_max_mm) m.inspected_faces += faces;
      }
    }
  }
  const double r = g.resolution_m();
  m.known_volume_m3 = static_cast<double>(m.known_voxels) * r * r * r;
  m.mapped_surface_m2 = static_cast<double>(m.surface_faces) * r * r;
  m.inspected_surface_m2 = static_cast<double>(m.inspected_faces) * r * r;
  if (m.surface_faces > 0) {
    m.coverage_ratio = static_cast<double>(m.inspected_faces) / static_cast<double>(m.surface_faces);
    m.points_per_m2 = static_cast<double>(m.surface_points) / m.mapped_surface_m2;
  }
  return m;
}

}  // namespace ballast::map

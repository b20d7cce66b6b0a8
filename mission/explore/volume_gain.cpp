#include "mission/explore/volume_gain.hpp"

#include <algorithm>

#include "mission/map/ray.hpp"

namespace ballast::mission {

std::size_t unique_volume_gain(const map::VoxelMap& map, const map::LidarRays& rays, const Pose& sensor_pose_world,
                               map::VoxelSet& out, const map::IndexBox* region) {
  out.clear();
  const map::GridGeometry& grid = map.grid();
  const Eigen::Vector3d origin = grid.to_grid(sensor_pose_world.position);
  const map::Index3 dims = grid.dims();
  const Eigen::Vector3d n(dims.x, dims.y, dims.z);
  if (!origin.allFinite() || !((origin.array() >= 0.0).all() && (origin.array() < n.array()).all())) return 0;
  constexpr double kInset = 1e-3;  // voxels
  const Eigen::Vector3d lo = Eigen::Vector3d::Constant(kInset);
  const Eigen::Vector3d hi = n - Eigen::Vector3d::Constant(kInset);
  const Eigen::Matrix3d rotation_grid =
      sensor_pose_world.orientation.normalized().toRotationMatrix() * (rays.range_m() * grid.inv_resolution());
  const std::uint8_t* state = map.state_bytes().data();
  auto visit = [&](std::int64_t idx, const std::int32_t cur[3]) {
    const std::uint8_t s = state[idx];
    if ((s & map::VoxelMap::kStateKnown) == 0) {
      if (region == nullptr || region->contains({cur[0], cur[1], cur[2]}))
        out.insert(static_cast<map::VoxelIndex>(idx));
      return true;
    }
    return (s & map::VoxelMap::kStateOccupied) == 0;
  };
  for (const Eigen::Vector3f& dir : rays.directions_sensor()) {
    const Eigen::Vector3d d = rotation_grid * dir.cast<double>();
    double t = 1.0;
    for (int k = 0; k < 3; ++k) {
      const double e = origin[k] + d[k];
      if (e > hi[k]) t = std::min(t, (hi[k] - origin[k]) / d[k]);
      if (e < lo[k]) t = std::min(t, (lo[k] - origin[k]) / d[k]);
    }
    const Eigen::Vector3d end = origin + std::max(t, 0.0) * d;
    map::walk_linear_ray<true>(map::make_grid_ray(origin, end, &dims), grid.stride_y(), grid.stride_z(), visit);
  }
  return out.size();
}

}  // namespace ballast::mission

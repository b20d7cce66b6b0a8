#include "mission/map/grid.hpp"

#include <limits>
#include <sstream>

namespace ballast::map {

Result<GridGeometry> GridGeometry::create(const Aabb& bounds, double resolution_m, std::size_t max_voxels) {
  if (!(std::isfinite(resolution_m) && resolution_m > 0.0)) {
    std::ostringstream msg;
    msg << "map resolution_m must be a positive number of metres, got " << resolution_m;
    return Error{msg.str()};
  }
  if (!bounds.valid()) {
    std::ostringstream msg;
    msg << "map bounds are not a valid box: min (" << bounds.min_m.transpose() << ") max (" << bounds.max_m.transpose()
        << ")";
    return Error{msg.str()};
  }
  GridGeometry g;
  g.resolution_m_ = resolution_m;
  g.inv_resolution_ = 1.0 / resolution_m;
  const Eigen::Vector3d lo = (bounds.min_m * g.inv_resolution_).array().floor();
  Eigen::Vector3d hi = (bounds.max_m * g.inv_resolution_).array().floor() + 1.0;  // voxel holding max is included
  const Eigen::Vector3d extent = hi - lo;
  // Keys are 32-bit; keep far from overflow so key + index arithmetic stays exact.
  constexpr double kKeyLimit = 1e9;
  if ((lo.array().abs() > kKeyLimit).any() || (hi.array().abs() > kKeyLimit).any()) {
    return Error{"map bounds are too far from the origin for the lattice keys at this resolution"};
  }
  const double count = extent.x() * extent.y() * extent.z();
  if (count > static_cast<double>(std::min(max_voxels, kMaxVoxels))) {
    std::ostringstream msg;
    msg << "map of " << extent.x() << " x " << extent.y() << " x " << extent.z() << " voxels (" << count
        << ") at resolution " << resolution_m << " m exceeds the limit of " << std::min(max_voxels, kMaxVoxels)
        << " voxels; use a coarser resolution or smaller bounds";
    return Error{msg.str()};
  }
  g.origin_key_ = {static_cast<std::int32_t>(lo.x()), static_cast<std::int32_t>(lo.y()),
                   static_cast<std::int32_t>(lo.z())};
  g.dims_ = {static_cast<std::int32_t>(extent.x()), static_cast<std::int32_t>(extent.y()),
             static_cast<std::int32_t>(extent.z())};
  g.stride_y_ = g.dims_.x;
  g.stride_z_ = static_cast<std::int64_t>(g.dims_.x) * g.dims_.y;
  g.voxel_count_ = static_cast<std::size_t>(g.stride_z_) * static_cast<std::size_t>(g.dims_.z);
  return g;
}

Aabb GridGeometry::bounds() const {
  const Eigen::Vector3d lo(origin_key_.x, origin_key_.y, origin_key_.z);
  const Eigen::Vector3d d(dims_.x, dims_.y, dims_.z);
  return {lo * resolution_m_, (lo + d) * resolution_m_};
}

IndexBox GridGeometry::index_box_of(const Aabb& box_world) const {
  if (!box_world.valid()) return {};
  const Eigen::Vector3d lo = to_grid(box_world.min_m).array().floor();
  const Eigen::Vector3d hi = to_grid(box_world.max_m).array().floor() + 1.0;
  auto clamp_axis = [](double v, std::int32_t n) {
    return static_cast<std::int32_t>(std::clamp(v, 0.0, static_cast<double>(n)));
  };
  return {{clamp_axis(lo.x(), dims_.x), clamp_axis(lo.y(), dims_.y), clamp_axis(lo.z(), dims_.z)},
          {clamp_axis(hi.x(), dims_.x), clamp_axis(hi.y(), dims_.y), clamp_axis(hi.z(), dims_.z)}};
}

}  // namespace ballast::map

#pragma once
// The voxel lattice of the map: small value types (Aabb, Index3, IndexBox) and GridGeometry, the mapping
// between world coordinates (ENU, metres) and voxel indices.
//
// The lattice is OctoMap's: voxel boundaries sit at integer multiples of the resolution, and the voxel that
// holds coordinate x has global key floor(x / resolution) (OctoMap's OcTreeKey minus its 2^15 offset,
// OcTreeBaseImpl::coordToKey). A map covers a box of that lattice, so a voxel of ours is exactly one leaf
// of an OcTree of the same resolution and .bt files map voxel-for-voxel (octomap_io.hpp).
#include <algorithm>
#include <cmath>
#include <cstdint>

#include <Eigen/Core>

#include "core/result.hpp"

namespace ballast::map {

/// Linear index of a voxel inside one map: x fastest, then y, then z.
using VoxelIndex = std::uint32_t;

/// An axis-aligned box in the world frame (ENU, metres). Valid when min_m <= max_m on every axis.
struct Aabb {
  Eigen::Vector3d min_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d max_m = Eigen::Vector3d::Zero();

  static Aabb from_center_size(const Eigen::Vector3d& center_m, const Eigen::Vector3d& size_m) {
    return {center_m - 0.5 * size_m, center_m + 0.5 * size_m};
  }
  [[nodiscard]] bool valid() const {
    return min_m.allFinite() && max_m.allFinite() && (min_m.array() <= max_m.array()).all();
  }
  /// Closed-box containment.
  [[nodiscard]] bool contains(const Eigen::Vector3d& p_m) const {
    return (p_m.array() >= min_m.array()).all() && (p_m.array() <= max_m.array()).all();
  }
  [[nodiscard]] Aabb inflated(double margin_m) const {
    return {min_m - Eigen::Vector3d::Constant(margin_m), max_m + Eigen::Vector3d::Constant(margin_m)};
  }
  [[nodiscard]] Aabb merged(const Aabb& other) const {
    return {min_m.cwiseMin(other.min_m), max_m.cwiseMax(other.max_m)};
  }
  [[nodiscard]] Eigen::Vector3d size_m() const { return max_m - min_m; }
};

/// Integer voxel coordinates inside a map (0 … dims-1 when in bounds).
struct Index3 {
  std::int32_t x = 0;
  std::int32_t y = 0;
  std::int32_t z = 0;
  friend bool operator==(const Index3&, const Index3&) = default;
};

/// A half-open box of voxel indices [min, max_exclusive). Empty when any max <= min.
struct IndexBox {
  Index3 min;
  Index3 max_exclusive;
  [[nodiscard]] bool empty() const {
    return max_exclusive.x <= min.x || max_exclusive.y <= min.y || max_exclusive.z <= min.z;
  }
  [[nodiscard]] Index3 dims() const {
    return {std::max(0, max_exclusive.x - min.x), std::max(0, max_exclusive.y - min.y),
            std::max(0, max_exclusive.z - min.z)};
  }
  [[nodiscard]] std::size_t voxel_count() const {
    const Index3 d = dims();
    return static_cast<std::size_t>(d.x) * static_cast<std::size_t>(d.y) * static_cast<std::size_t>(d.z);
  }
  [[nodiscard]] bool contains(const Index3& i) const {
    return i.x >= min.x && i.y >= min.y && i.z >= min.z && i.x < max_exclusive.x && i.y < max_exclusive.y &&
           i.z < max_exclusive.z;
  }
  [[nodiscard]] IndexBox intersected(const IndexBox& o) const {
    return {{std::max(min.x, o.min.x), std::max(min.y, o.min.y), std::max(min.z, o.min.z)},
            {std::min(max_exclusive.x, o.max_exclusive.x), std::min(max_exclusive.y, o.max_exclusive.y),
             std::min(max_exclusive.z, o.max_exclusive.z)}};
  }
};

/// The lattice box a map covers. Immutable after creation; cheap to copy.
class GridGeometry {
 public:
  /// Largest map: linear indices must fit VoxelIndex with one value to spare.
  static constexpr std::size_t kMaxVoxels = 0xFFFF'FFFEULL;

  /// The smallest lattice box of edge `resolution_m` that contains `bounds`. Fails (with the reason) on a
  /// non-positive or non-finite resolution, an invalid box, or more than `max_voxels` voxels.
  static Result<GridGeometry> create(const Aabb& bounds, double resolution_m, std::size_t max_voxels = kMaxVoxels);

  [[nodiscard]] double resolution_m() const { return resolution_m_; }
  [[nodiscard]] double inv_resolution() const { return inv_resolution_; }
  [[nodiscard]] const Index3& dims() const { return dims_; }
  /// Global lattice key (floor(x / resolution)) of voxel (0, 0, 0).
  [[nodiscard]] const Index3& origin_key() const { return origin_key_; }
  [[nodiscard]] std::size_t voxel_count() const { return voxel_count_; }
  [[nodiscard]] std::int64_t stride_y() const { return stride_y_; }
  [[nodiscard]] std::int64_t stride_z() const { return stride_z_; }
  [[nodiscard]] IndexBox full_box() const { return {{0, 0, 0}, dims_}; }
  /// The world box the lattice covers (voxel faces).
  [[nodiscard]] Aabb bounds() const;

  /// Continuous grid coordinates: voxel i spans [i, i + 1) on each axis. Computed as x / r − key0, which is
  /// OctoMap's key arithmetic, so floor() of it is the voxel OctoMap would pick.
  [[nodiscard]] Eigen::Vector3d to_grid(const Eigen::Vector3d& p_world_m) const {
    return p_world_m * inv_resolution_ - Eigen::Vector3d(static_cast<double>(origin_key_.x),
                                                         static_cast<double>(origin_key_.y),
                                                         static_cast<double>(origin_key_.z));
  }
  /// The voxel containing `p_world_m`; false (and `out` untouched) when outside the lattice or not finite.
  bool index_of(const Eigen::Vector3d& p_world_m, Index3* out) const {
    const Eigen::Vector3d g = to_grid(p_world_m);
    if (!(g.x() >= 0.0 && g.y() >= 0.0 && g.z() >= 0.0)) return false;  // also rejects NaN
    if (!(g.x() < dims_.x && g.y() < dims_.y && g.z() < dims_.z)) return false;
    *out = {static_cast<std::int32_t>(g.x()), static_cast<std::int32_t>(g.y()), static_cast<std::int32_t>(g.z())};
    return true;
  }
  [[nodiscard]] bool in_bounds(const Index3& i) const {
    return i.x >= 0 && i.y >= 0 && i.z >= 0 && i.x < dims_.x && i.y < dims_.y && i.z < dims_.z;
  }
  /// Precondition: in_bounds(i).
  [[nodiscard]] VoxelIndex linear(const Index3& i) const {
    return static_cast<VoxelIndex>(i.x + stride_y_ * i.y + stride_z_ * i.z);
  }
  [[nodiscard]] Index3 unlinear(VoxelIndex v) const {
    const auto iv = static_cast<std::int64_t>(v);
    return {static_cast<std::int32_t>(iv % stride_y_), static_cast<std::int32_t>((iv / stride_y_) % dims_.y),
            static_cast<std::int32_t>(iv / stride_z_)};
  }
  /// World coordinates of a voxel centre (also valid for indices outside the lattice).
  [[nodiscard]] Eigen::Vector3d center_of(const Index3& i) const {
    return {(static_cast<double>(origin_key_.x + i.x) + 0.5) * resolution_m_,
            (static_cast<double>(origin_key_.y + i.y) + 0.5) * resolution_m_,
            (static_cast<double>(origin_key_.z + i.z) + 0.5) * resolution_m_};
  }
  [[nodiscard]] Eigen::Vector3d center_of(VoxelIndex v) const { return center_of(unlinear(v)); }
  /// The voxels that overlap `box_world` (closed box), clipped to the lattice; empty if none.
  [[nodiscard]] IndexBox index_box_of(const Aabb& box_world) const;

  friend bool operator==(const GridGeometry& a, const GridGeometry& b) {
    return a.resolution_m_ == b.resolution_m_ && a.origin_key_ == b.origin_key_ && a.dims_ == b.dims_;
  }

 private:
  double resolution_m_ = 0.0;
  double inv_resolution_ = 0.0;
  Index3 origin_key_;
  Index3 dims_;
  std::int64_t stride_y_ = 0;
  std::int64_t stride_z_ = 0;
  std::size_t voxel_count_ = 0;
};

}  // namespace ballast::map

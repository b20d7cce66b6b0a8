#pragma once
// Euclidean distance field over a box of the map (a compartment, or the whole map): for every voxel, the exact
// Euclidean distance from its centre to the centre of the nearest obstacle voxel of the box (0 on obstacles).
//
// Method: Felzenszwalb & Huttenlocher, "Distance Transforms of Sampled Functions" (Theory of Computing 8, 2012):
// the squared distance transform is separable; a first pass gives 1-D distances along x by two sweeps, the y
// and z passes take the lower envelope of parabolas. All squared distances are integers in voxel units held
// exactly in float/double, so the result is exact (the tests compare with brute force), not an approximation
// like brushfire propagation (dynamicEDT3D).
//
// Obstacles are the occupied voxels, plus the unknown ones when EsdfOptions::unknown_is_occupied. A box without
// obstacles has +inf everywhere. The buffers are sized once by create(); compute() never allocates.
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "core/result.hpp"
#include "mission/map/grid.hpp"
#include "mission/map/voxel_map.hpp"

namespace ballast::map {

struct EsdfOptions {
  bool unknown_is_occupied = false;  ///< treat unknown voxels as obstacles (conservative clearance)
};

class Esdf {
 public:
  /// Buffers for boxes of up to `max_box_voxels` voxels of `grid` (use grid.voxel_count() for the whole map).
  static Result<Esdf> create(const GridGeometry& grid, std::size_t max_box_voxels);

  /// Computes the field over `box` (clipped to the map). Fails if the clipped box is empty, larger than the
  /// capacity, or `map` has another lattice.
  Status compute(const VoxelMap& map, const IndexBox& box, const EsdfOptions& options = {});
  /// The same for the voxels overlapping a world box.
  Status compute(const VoxelMap& map, const Aabb& box_world, const EsdfOptions& options = {});

  /// The box of the last successful compute (empty before).
  [[nodiscard]] const IndexBox& box() const { return box_; }
  [[nodiscard]] std::size_t obstacle_count() const { return obstacles_; }

  /// Distance (m) at a voxel centre (map indices); NaN outside the computed box, +inf without obstacles.
  [[nodiscard]] float distance_m(const Index3& i) const {
    if (!box_.contains(i)) return std::numeric_limits<float>::quiet_NaN();
    return dist_[local(i)];
  }

  struct Sample {
    bool valid = false;                                  ///< the point lies within the computed box
    double distance_m = 0.0;                             ///< trilinear interpolation of the voxel-centre distances
    Eigen::Vector3d gradient = Eigen::Vector3d::Zero();  ///< of the interpolant, per metre (points away from obstacles)
  };
  /// Trilinear distance and its gradient at any point of the box (neighbours beyond the box edge are clamped to
  /// it). Distance +inf and zero gradient when a neighbour is +inf (no obstacle in the box).
  [[nodiscard]] Sample sample(const Eigen::Vector3d& p_world_m) const;

 private:
  [[nodiscard]] std::size_t local(const Index3& i) const {
    return static_cast<std::size_t>(i.x - box_.min.x) +
           dims_x_ *
               (static_cast<std::size_t>(i.y - box_.min.y) + dims_y_ * static_cast<std::size_t>(i.z - box_.min.z));
  }
  void transform_line(std::size_t n);

  GridGeometry grid_;
  IndexBox box_;
  std::size_t dims_x_ = 0, dims_y_ = 0;
  std::size_t obstacles_ = 0;
  std::vector<float> dist_;  // squared voxel distances while computing, metres after
  // Felzenszwalb–Huttenlocher scratch for one line.
  std::vector<double> f_, d_, z_;
  std::vector<std::int32_t> v_;
};

}  // namespace ballast::map

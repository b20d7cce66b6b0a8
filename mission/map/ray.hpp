#pragma once
// Integer ray traversal through the voxel lattice: the 3-D DDA of Amanatides & Woo, "A Fast Voxel
// Traversal Algorithm for Ray Tracing" (Eurographics 1987), in continuous grid coordinates (grid.hpp:
// voxel i spans [i, i + 1)).
//
// Guarantees:
// - The walk visits the voxel of `from`, then one face-neighbour per step, and ends at the voxel of `to`:
//   exactly |Δx| + |Δy| + |Δz| steps, whatever the rounding, because an axis whose index has reached the end
//   is never stepped again. Zero-length rays visit one voxel.
// - Ties (the ray crosses an edge or corner) are broken like OctoMap's computeRayKeys (OcTreeBaseImpl.hxx):
//   of two equal crossings the later axis (y before x, z before y) is stepped first, so our voxel sequences
//   match OctoMap's wherever the arithmetic agrees.
// - A point exactly on a voxel face belongs to the voxel above it (floor), as in OctoMap.
// - With `clip_to_grid`, every visited voxel lies inside the lattice: the segment is cut where it leaves the
//   box and both end indices are clamped, and each index moves monotonically between them.
#include <cmath>
#include <cstdint>
#include <limits>

#include <Eigen/Core>

#include "mission/map/grid.hpp"

namespace ballast::map {

struct GridRay {
  Index3 start;
  Index3 end;
  std::int32_t step[3] = {0, 0, 0};       ///< -1, 0, +1 per axis
  std::int32_t remaining[3] = {0, 0, 0};  ///< steps left per axis
  double t_max[3] = {0, 0, 0};            ///< ray parameter of the next face crossing per axis (inf: none)
  double t_delta[3] = {0, 0, 0};          ///< parameter advance per voxel per axis
  bool clipped = false;                   ///< `to` lay outside the lattice and the ray was cut at its face

  [[nodiscard]] std::int32_t total_steps() const { return remaining[0] + remaining[1] + remaining[2]; }

  /// The axis of the next step (precondition: total_steps() > 0). OctoMap's comparison order.
  [[nodiscard]] int next_axis() const {
    if (t_max[0] < t_max[1]) return t_max[0] < t_max[2] ? 0 : 2;
    return t_max[1] < t_max[2] ? 1 : 2;
  }
  /// Advances one voxel along `axis` (from next_axis()).
  void advance(int axis) {
    if (--remaining[axis] == 0) {
      t_max[axis] = std::numeric_limits<double>::infinity();
    } else {
      t_max[axis] += t_delta[axis];
    }
  }
};

/// Sets up the walk from `from_grid` to `to_grid` (continuous grid coordinates). Without clipping the
/// indices are floor() of the end points, unbounded. Precondition for `clip_to_grid`: `from_grid` inside
/// [0, dims) on every axis.
inline GridRay make_grid_ray(const Eigen::Vector3d& from_grid, Eigen::Vector3d to_grid, const Index3* clip_dims) {
  GridRay r;
  Eigen::Vector3d d = to_grid - from_grid;
  if (clip_dims != nullptr) {
    const double n[3] = {static_cast<double>(clip_dims->x), static_cast<double>(clip_dims->y),
                         static_cast<double>(clip_dims->z)};
    double t_exit = 1.0;
    for (int k = 0; k < 3; ++k) {
      if (d[k] > 0.0) {
        t_exit = std::min(t_exit, (n[k] - from_grid[k]) / d[k]);
      } else if (d[k] < 0.0) {
        t_exit = std::min(t_exit, -from_grid[k] / d[k]);
      }
    }
    if (t_exit < 1.0) {
      r.clipped = true;
      to_grid = from_grid + d * std::max(t_exit, 0.0);
    }
  }
  std::int32_t a[3];
  std::int32_t b[3];
  for (int k = 0; k < 3; ++k) {
    double fa = std::floor(from_grid[k]);
    double fb = std::floor(to_grid[k]);
    if (clip_dims != nullptr) {
      const double hi = static_cast<double>(k == 0 ? clip_dims->x : (k == 1 ? clip_dims->y : clip_dims->z)) - 1.0;
      fa = std::clamp(fa, 0.0, hi);
      fb = std::clamp(fb, 0.0, hi);
    }
    a[k] = static_cast<std::int32_t>(fa);
    b[k] = static_cast<std::int32_t>(fb);
    const std::int32_t diff = b[k] - a[k];
    r.step[k] = diff > 0 ? 1 : (diff < 0 ? -1 : 0);
    r.remaining[k] = diff >= 0 ? diff : -diff;
    if (r.remaining[k] == 0 || d[k] == 0.0) {
      // d[k] == 0 with diff != 0 happens only after clamping; never step an axis the ray does not move along
      // unless the index must change, then step it last.
      r.t_max[k] = r.remaining[k] == 0 ? std::numeric_limits<double>::infinity() : std::numeric_limits<double>::max();
      r.t_delta[k] = 0.0;
    } else {
      const double border = static_cast<double>(a[k] + (r.step[k] > 0 ? 1 : 0));
      r.t_max[k] = (border - from_grid[k]) / d[k];
      r.t_delta[k] = 1.0 / std::abs(d[k]);
    }
  }
  r.start = {a[0], a[1], a[2]};
  r.end = {b[0], b[1], b[2]};
  return r;
}

/// Calls visit(Index3) for every voxel of the ray, start and end included, until visit returns false.
/// Returns the number of voxels visited.
template <class Visit>
std::int32_t walk_grid_ray(GridRay r, Visit&& visit) {
  Index3 cur = r.start;
  std::int32_t visited = 1;
  if (!visit(cur)) return visited;
  for (std::int32_t n = r.total_steps(); n > 0; --n) {
    const int axis = r.next_axis();
    if (axis == 0) {
      cur.x += r.step[0];
    } else if (axis == 1) {
      cur.y += r.step[1];
    } else {
      cur.z += r.step[2];
    }
    r.advance(axis);
    ++visited;
    if (!visit(cur)) break;
  }
  return visited;
}

}  // namespace ballast::map

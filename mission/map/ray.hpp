#pragma once
// Integer ray traversal through the voxel lattice: the 3-D DDA of Amanatides & Woo, "A Fast Voxel
// Traversal Algorithm for Ray Tracing" (Eurographics 1987), in exact integer arithmetic.
//
// The end points, in continuous grid coordinates (grid.hpp: voxel i spans [i, i + 1)), are quantised (floor) to
// 2^-16 of a voxel (0.8 µm at 5 cm voxels, finer than OctoMap's float coordinates). From then on everything is
// integer: the ray parameter of the next face crossing on axis k is t_k = num_k / |D_k| (num_k: distance to
// that face), and the walk keeps the three pairwise differences e_ij = num_i |D_j| − num_j |D_i| (the sign of
// t_i − t_j), updated by additions as in Bresenham's algorithm, so every comparison is exact.
//
// Guarantees:
// - The walk visits the voxel of `from`, then one face-neighbour per step, and ends at the voxel of `to`:
//   exactly |Δx| + |Δy| + |Δz| steps. Every visited voxel lies in the index box spanned by the two end voxels
//   (indices move monotonically), so a walk between two voxels of the lattice never leaves it.
// - Ties (the ray passes exactly through an edge or corner) are broken like OctoMap's computeRayKeys
//   (OcTreeBaseImpl.hxx): of two equal crossings the later axis is stepped first (y before x, z before y) —
//   except for an axis whose walk ends exactly on a face while moving down it (next paragraph), which loses its
//   ties with the other axes.
// - A point exactly on a voxel face belongs to the voxel above it (floor), as in OctoMap. So a walk moving down
//   an axis whose quantised end lies exactly on a face ends in the voxel above that face: the segment reaches the
//   face at t = 1 but never crosses it. The pairwise terms still see that crossing at t = 1, and when another axis
//   really crosses a face at t = 1 too (a ray ending on a voxel edge or corner), OctoMap's tie-break would take
//   the false crossing and leave the end voxel's box — one voxel outside the lattice for a clipped ray, whose cut
//   point on a low lattice face is always such an end. The end point is therefore taken an infinitesimal above the
//   face on that axis (a symbolic perturbation: every strict comparison is unchanged, only that axis's ties flip),
//   so its last crossing comes after t = 1 and is never taken.
// - With `clip_dims`, the segment is cut where it leaves the lattice (`clipped` is set) and both quantised end
//   points are clamped inside it, so every visited voxel is in the lattice whatever the input.
// - No overflow: the fraction bits are lowered for very long rays so that products stay below 2^60.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include <Eigen/Core>

#include "mission/map/grid.hpp"

namespace ballast::map {

struct GridRay {
  /// Pairwise term of an axis that never steps: beyond any reachable value (those stay below 2^60).
  static constexpr std::int64_t kNever = std::int64_t{1} << 62;
  static constexpr int kDefaultFractionBits = 16;

  Index3 start;
  Index3 end;
  std::int32_t step[3] = {0, 0, 0};  ///< -1, 0, +1 per axis
  std::int32_t steps = 0;            ///< |Δx| + |Δy| + |Δz|
  bool clipped = false;              ///< `to` lay outside the lattice and the ray was cut at its face
  /// e[0] = e_xy, e[1] = e_xz, e[2] = e_yz: negative when the first axis crosses its next face first.
  std::int64_t e[3] = {0, 0, 0};
  /// Scaled |D| per axis times one voxel: stepping x adds a[1] to e_xy and a[2] to e_xz, stepping y subtracts
  /// a[0] from e_xy and adds a[2] to e_yz, stepping z subtracts a[0] from e_xz and a[1] from e_yz.
  std::int64_t a[3] = {0, 0, 0};

  /// The axis of the next step: OctoMap's comparison order (x if t_x < t_y and t_x < t_z, else y if t_y < t_z,
  /// else z).
  [[nodiscard]] int next_axis() const {
    if (e[0] < 0) return e[1] < 0 ? 0 : 2;
    return e[2] < 0 ? 1 : 2;
  }
  void advance(int axis) {
    if (axis == 0) {
      e[0] += a[1];
      e[1] += a[2];
    } else if (axis == 1) {
      e[0] -= a[0];
      e[2] += a[2];
    } else {
      e[1] -= a[0];
      e[2] -= a[1];
    }
  }
};

/// Sets up the walk from `from_grid` to `to_grid` (continuous grid coordinates, finite). With `clip_dims`,
/// `from_grid` must lie inside [0, dims] (it is clamped into the lattice).
inline GridRay make_grid_ray(const Eigen::Vector3d& from_grid, Eigen::Vector3d to_grid, const Index3* clip_dims) {
  GridRay r;
  const Eigen::Vector3d d = to_grid - from_grid;
  double n[3] = {0, 0, 0};
  if (clip_dims != nullptr) {
    n[0] = clip_dims->x;
    n[1] = clip_dims->y;
    n[2] = clip_dims->z;
    const bool inside = to_grid.x() >= 0.0 && to_grid.y() >= 0.0 && to_grid.z() >= 0.0 && to_grid.x() < n[0] &&
                        to_grid.y() < n[1] && to_grid.z() < n[2];
    if (!inside) {  // cut at the face where the segment leaves the lattice (divisions only here)
      double t_exit = 1.0;
      for (int k = 0; k < 3; ++k) {
        if (d[k] > 0.0) {
          t_exit = std::min(t_exit, (n[k] - from_grid[k]) / d[k]);
        } else if (d[k] < 0.0) {
          t_exit = std::min(t_exit, -from_grid[k] / d[k]);
        }
      }
      r.clipped = true;
      to_grid = from_grid + d * std::clamp(t_exit, 0.0, 1.0);
    }
  }
  // Fraction bits: keep ((|D| + 1 voxel) · 2^bits)^2 below 2^60.
  const double extent = std::max({std::abs(d[0]), std::abs(d[1]), std::abs(d[2])}) + 2.0;
  int bits = GridRay::kDefaultFractionBits;
  if (extent > 16384.0) {  // 2 (log2 16384 + 16) = 60
    while (bits > 0 && 2.0 * (std::log2(extent) + bits) > 60.0) --bits;
  }
  const double scale = std::ldexp(1.0, bits);
  const std::int64_t one = std::int64_t{1} << bits;
  std::int64_t p0[3];
  std::int64_t p1[3];
  for (int k = 0; k < 3; ++k) {
    // floor, not round: x · 2^bits is exact, so the end voxels are exactly floor(from) and floor(to).
    if (clip_dims != nullptr) {
      // Clamped to [0, n): for non-negative values truncation is floor, and cheaper than std::floor.
      const std::int64_t hi = static_cast<std::int64_t>(n[k]) * one - 1;
      p0[k] = std::min(static_cast<std::int64_t>(std::max(from_grid[k] * scale, 0.0)), hi);
      p1[k] = std::min(static_cast<std::int64_t>(std::max(to_grid[k] * scale, 0.0)), hi);
    } else {
      p0[k] = static_cast<std::int64_t>(std::floor(from_grid[k] * scale));
      p1[k] = static_cast<std::int64_t>(std::floor(to_grid[k] * scale));
    }
  }
  std::int64_t abs_d[3];
  std::int64_t num[3];
  std::int32_t start[3];
  std::int32_t end[3];
  for (int k = 0; k < 3; ++k) {
    start[k] = static_cast<std::int32_t>(p0[k] >> bits);  // arithmetic shift: floor
    end[k] = static_cast<std::int32_t>(p1[k] >> bits);
    const std::int64_t dk = p1[k] - p0[k];
    abs_d[k] = dk >= 0 ? dk : -dk;
    const std::int32_t diff = end[k] - start[k];
    r.step[k] = diff > 0 ? 1 : (diff < 0 ? -1 : 0);
    r.steps += diff >= 0 ? diff : -diff;
    // Distance (fixed point) from `from` to the first face crossed along the step direction.
    num[k] = r.step[k] > 0 ? (static_cast<std::int64_t>(start[k]) + 1) * one - p0[k]
                           : p0[k] - static_cast<std::int64_t>(start[k]) * one;
    r.a[k] = one * abs_d[k];
  }
  // An axis moving down to an end exactly on a face (header: "A point exactly on a voxel face ..."): with its end
  // point ε above the face, |D| shrinks by ε and e_ij = num_i |D_j| − num_j |D_i| changes by −ε·num_i when it is
  // the second axis j of the pair (its ties now go to i) and by +ε·num_j when it is the first (ties already go to
  // j). As the e terms are integers, −ε is −1 on the pairs where only the second axis ends that way; the order
  // this gives (such axes last, the rest by OctoMap's rule) is a total order, so next_axis stays consistent.
  bool ends_on_face_going_down[3];
  for (int k = 0; k < 3; ++k) ends_on_face_going_down[k] = r.step[k] < 0 && (p1[k] & (one - 1)) == 0;
  auto pair = [&](int i, int j) {
    const std::int64_t e = num[i] * abs_d[j] - num[j] * abs_d[i];
    return ends_on_face_going_down[j] && !ends_on_face_going_down[i] ? e - 1 : e;
  };
  r.e[0] = pair(0, 1);
  r.e[1] = pair(0, 2);
  r.e[2] = pair(1, 2);
  // Axes that never step have t = ∞ (applied in this order, the cases with two still axes come out right).
  if (r.step[0] == 0) r.e[0] = r.e[1] = GridRay::kNever;
  if (r.step[1] == 0) {
    r.e[0] = -GridRay::kNever;
    r.e[2] = GridRay::kNever;
  }
  if (r.step[2] == 0) r.e[1] = r.e[2] = -GridRay::kNever;
  r.start = {start[0], start[1], start[2]};
  r.end = {end[0], end[1], end[2]};
  return r;
}

/// Calls visit(Index3) for every voxel of the ray, start and end included, until visit returns false.
/// Returns the number of voxels visited.
template <class Visit>
std::int32_t walk_grid_ray(GridRay r, Visit&& visit) {
  Index3 cur = r.start;
  std::int32_t visited = 1;
  if (!visit(cur)) return visited;
  for (std::int32_t n = r.steps; n > 0; --n) {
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

/// The same walk over linear voxel indices (strides 1, stride_y, stride_z), for the hot loops. A step picks its
/// axis without branches: the signs of the pairwise terms become masks (arithmetic shift), so the unpredictable
/// choice costs no mispredictions, and everything stays in registers.
struct LinearWalk {
  std::int64_t exy, exz, eyz;
  std::int64_t ax, ay, az;
  std::int64_t d0, d1, d2;  ///< signed index change per axis step
  std::int64_t idx;         ///< current voxel

  LinearWalk(const GridRay& r, std::int64_t stride_y, std::int64_t stride_z)
      : exy(r.e[0]),
        exz(r.e[1]),
        eyz(r.e[2]),
        ax(r.a[0]),
        ay(r.a[1]),
        az(r.a[2]),
        d0(r.step[0]),
        d1(r.step[1] * stride_y),
        d2(r.step[2] * stride_z),
        idx(r.start.x + stride_y * r.start.y + stride_z * r.start.z) {}

  /// Advances one voxel; returns the masks (all ones or zero) of the axis stepped, for callers tracking Index3.
  [[gnu::always_inline]] inline void step(std::int64_t* mask_x = nullptr, std::int64_t* mask_y = nullptr,
                                          std::int64_t* mask_z = nullptr) {
    const std::int64_t lt_xy = exy >> 63;  // −1 when t_x < t_y (arithmetic shift)
    const std::int64_t lt_xz = exz >> 63;
    const std::int64_t lt_yz = eyz >> 63;
    const std::int64_t mx = lt_xy & lt_xz;
    const std::int64_t my = ~lt_xy & lt_yz;
    const std::int64_t mz = ~(mx | my);
    exy += (ay & mx) - (ax & my);
    exz += (az & mx) - (ax & mz);
    eyz += (az & my) - (ay & mz);
    idx += (d0 & mx) | (d1 & my) | (d2 & mz);
    if (mask_x != nullptr) {
      *mask_x = mx;
      *mask_y = my;
      *mask_z = mz;
    }
  }
};

/// Calls visit(index) — or visit(index, xyz[3]) with kTrackIndex — for the start voxel and after every step of
/// the walk; returning false stops it.
template <bool kTrackIndex = false, class Visit>
void walk_linear_ray(const GridRay& r, std::int64_t stride_y, std::int64_t stride_z, Visit&& visit) {
  LinearWalk w(r, stride_y, stride_z);
  std::int32_t cur[3] = {r.start.x, r.start.y, r.start.z};
  if constexpr (kTrackIndex) {
    if (!visit(w.idx, static_cast<const std::int32_t*>(cur))) return;
    std::int64_t mx = 0, my = 0, mz = 0;
    for (std::int32_t n = r.steps; n > 0; --n) {
      w.step(&mx, &my, &mz);
      cur[0] += r.step[0] & static_cast<std::int32_t>(mx);
      cur[1] += r.step[1] & static_cast<std::int32_t>(my);
      cur[2] += r.step[2] & static_cast<std::int32_t>(mz);
      if (!visit(w.idx, static_cast<const std::int32_t*>(cur))) return;
    }
  } else {
    if (!visit(w.idx)) return;
    for (std::int32_t n = r.steps; n > 0; --n) {
      w.step();
      if (!visit(w.idx)) return;
    }
  }
}

}  // namespace ballast::map

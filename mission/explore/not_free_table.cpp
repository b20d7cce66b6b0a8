#include "mission/explore/not_free_table.hpp"

#include <algorithm>
#include <cmath>

namespace ballast::mission {
namespace {

/// Pieces shorter than this (grid units, largest axis) are decided by the map's own swept-box check.
constexpr double kLeafLength_voxels = 1.0;
/// Bisection depth bound: 2^24 voxels of sweep, far beyond any edge (a safety net, not a tuning knob).
constexpr int kMaxDepth = 24;

/// The map's positive-overlap test on one axis for a box at rest (queries.cpp t_overlap with d = 0), written with
/// the same operations so that it rounds the same way.
bool overlaps_at_rest(double p, double h, std::int32_t n) {
  const double a = n - p - h;
  const double b = n + 1.0 - p + h;
  return a < 0.0 && 0.0 < b;
}

}  // namespace

NotFreeTable::NotFreeTable(std::size_t capacity_entries) : sums_(capacity_entries, 0U), capacity_(capacity_entries) {}

bool NotFreeTable::build(const map::VoxelMap& map, const map::IndexBox& region) {
  region_ = {};
  free_bounds_ = {};
  const map::IndexBox r = region.intersected(map.grid().full_box());
  if (r.empty()) return false;
  const map::Index3 n = r.dims();
  const std::size_t entries =
      static_cast<std::size_t>(n.x + 1) * static_cast<std::size_t>(n.y + 1) * static_cast<std::size_t>(n.z + 1);
  const bool fits = entries <= capacity_;
  const std::uint8_t* state = map.state_bytes().data();
  const map::GridGeometry& grid = map.grid();
  // Known and not occupied (nor held: voxel_map.hpp) is free; occupied implies known, so 0b01 is the only free state.
  constexpr std::uint8_t kMask = map::VoxelMap::kStateKnown | map::VoxelMap::kStateOccupied | map::VoxelMap::kStateHeld;
  constexpr std::uint8_t kFree = map::VoxelMap::kStateKnown;
  map::Index3 lo{n.x, n.y, n.z};
  map::Index3 hi{-1, -1, -1};
  auto note_row = [&](std::int32_t first, std::int32_t last, std::int32_t y, std::int32_t z) {
    if (first > last) return;
    lo = {std::min(lo.x, first), std::min(lo.y, y), std::min(lo.z, z)};
    hi = {std::max(hi.x, last), std::max(hi.y, y), std::max(hi.z, z)};
  };
  if (fits) {
    sx_ = static_cast<std::size_t>(n.x) + 1;
    sy_ = static_cast<std::size_t>(n.y) + 1;
    std::fill(sums_.begin(), sums_.begin() + static_cast<std::ptrdiff_t>(sx_ * sy_), 0U);  // plane z = 0
  }
  for (std::int32_t z = 1; z <= n.z; ++z) {
    if (fits) std::fill_n(sums_.begin() + static_cast<std::ptrdiff_t>(at(0, 0, z)), sx_, 0U);  // row y = 0
    for (std::int32_t y = 1; y <= n.y; ++y) {
      const std::uint8_t* row = state + grid.linear({r.min.x, r.min.y + y - 1, r.min.z + z - 1});
      std::int32_t first = n.x;
      std::int32_t last = -1;
      if (!fits) {
        for (std::int32_t x = 0; x < n.x; ++x) {
          if ((row[x] & kMask) == kFree) {
            first = std::min(first, x);
            last = x;
          }
        }
        note_row(first, last, y - 1, z - 1);
        continue;
      }
      std::uint32_t* cur = sums_.data() + at(0, y, z);
      const std::uint32_t* below = sums_.data() + at(0, y - 1, z);
      const std::uint32_t* back = sums_.data() + at(0, y, z - 1);
      const std::uint32_t* back_below = sums_.data() + at(0, y - 1, z - 1);
      cur[0] = 0;
      std::uint32_t run = 0;
      for (std::int32_t x = 1; x <= n.x; ++x) {
        const bool free = (row[x - 1] & kMask) == kFree;
        if (free) {
          first = std::min(first, x - 1);
          last = x - 1;
        }
        run += free ? 0U : 1U;
        cur[x] = run + below[x] + back[x] - back_below[x];  // wraps modulo 2^32; differences stay exact
      }
      note_row(first, last, y - 1, z - 1);
    }
  }
  if (hi.x >= 0) {
    free_bounds_ = {{r.min.x + lo.x, r.min.y + lo.y, r.min.z + lo.z},
                    {r.min.x + hi.x + 1, r.min.y + hi.y + 1, r.min.z + hi.z + 1}};
  }
  if (!fits) return false;
  region_ = r;
  return true;
}

std::uint32_t NotFreeTable::count(const map::IndexBox& box) const {
  const std::int32_t x0 = box.min.x - region_.min.x;
  const std::int32_t y0 = box.min.y - region_.min.y;
  const std::int32_t z0 = box.min.z - region_.min.z;
  const std::int32_t x1 = box.max_exclusive.x - region_.min.x;
  const std::int32_t y1 = box.max_exclusive.y - region_.min.y;
  const std::int32_t z1 = box.max_exclusive.z - region_.min.z;
  const std::uint32_t* s = sums_.data();
  return s[at(x1, y1, z1)] - s[at(x0, y1, z1)] - s[at(x1, y0, z1)] - s[at(x1, y1, z0)] + s[at(x0, y0, z1)] +
         s[at(x0, y1, z0)] + s[at(x1, y0, z0)] - s[at(x0, y0, z0)];
}

bool NotFreeTable::bounding_box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Eigen::Vector3d& h,
                                map::IndexBox* out) const {
  // queries.cpp index_range: n0 = floor(min − h), n1 = ceil(max + h) − 1 (open overlap).
  std::int32_t n0[3];
  std::int32_t n1[3];
  for (int k = 0; k < 3; ++k) {
    const double a = std::floor(lo[k] - h[k]);
    const double b = std::ceil(hi[k] + h[k]) - 1.0;
    if (!(a >= -1e9 && b <= 1e9)) return false;  // far outside any lattice (or not finite)
    n0[k] = static_cast<std::int32_t>(a);
    n1[k] = static_cast<std::int32_t>(b);
  }
  *out = {{n0[0], n0[1], n0[2]}, {n1[0] + 1, n1[1] + 1, n1[2] + 1}};
  return region_.contains(out->min) &&
         region_.contains({out->max_exclusive.x - 1, out->max_exclusive.y - 1, out->max_exclusive.z - 1});
}

bool NotFreeTable::box_free(const map::VoxelMap& map, const Eigen::Vector3d& center_world_m,
                            const map::RobotBox& robot) const {
  if (!center_world_m.allFinite()) return false;  // the map's answer: outside
  const map::GridGeometry& grid = map.grid();
  const Eigen::Vector3d p = grid.to_grid(center_world_m);
  const Eigen::Vector3d h = robot.half_extents_m() * grid.inv_resolution();
  map::IndexBox b;
  if (!built() || !bounding_box(p, p, h, &b)) {
    return map::box_collision(map, center_world_m, robot) == map::CollisionStatus::kFree;
  }
  // Fast rejection with one byte: the voxel holding the centre lies under the box (h > 0). Most rejected samples
  // lie in walls or unknown space, and the eight table reads are cache misses, this one read often is not.
  const map::Index3 c{static_cast<std::int32_t>(std::floor(p.x())), static_cast<std::int32_t>(std::floor(p.y())),
                      static_cast<std::int32_t>(std::floor(p.z()))};
  if ((map.state_bytes()[grid.linear(c)] & (map::VoxelMap::kStateKnown | map::VoxelMap::kStateOccupied |
                                            map::VoxelMap::kStateHeld)) != map::VoxelMap::kStateKnown) {
    return false;
  }
  // The map trims the z and y layers whose overlap is empty after rounding (it reads whole x rows).
  while (b.min.z < b.max_exclusive.z && !overlaps_at_rest(p.z(), h.z(), b.min.z)) ++b.min.z;
  while (b.min.z < b.max_exclusive.z && !overlaps_at_rest(p.z(), h.z(), b.max_exclusive.z - 1)) --b.max_exclusive.z;
  while (b.min.y < b.max_exclusive.y && !overlaps_at_rest(p.y(), h.y(), b.min.y)) ++b.min.y;
  while (b.min.y < b.max_exclusive.y && !overlaps_at_rest(p.y(), h.y(), b.max_exclusive.y - 1)) --b.max_exclusive.y;
  return b.empty() || count(b) == 0;
}

bool NotFreeTable::segment_free(const map::VoxelMap& map, const Eigen::Vector3d& from_world_m,
                                const Eigen::Vector3d& to_world_m, const map::RobotBox& robot) const {
  if (!from_world_m.allFinite() || !to_world_m.allFinite()) return false;
  if (!built()) return map::segment_collision(map, from_world_m, to_world_m, robot) == map::CollisionStatus::kFree;
  const Eigen::Vector3d h = robot.half_extents_m() * map.grid().inv_resolution();
  return segment_free_grid(map, from_world_m, to_world_m, h, robot, 0);
}

bool NotFreeTable::segment_free_grid(const map::VoxelMap& map, const Eigen::Vector3d& a_world,
                                     const Eigen::Vector3d& b_world, const Eigen::Vector3d& h,
                                     const map::RobotBox& robot, int depth) const {
  const map::GridGeometry& grid = map.grid();
  const Eigen::Vector3d p = grid.to_grid(a_world);
  const Eigen::Vector3d d = grid.to_grid(b_world) - p;
  const Eigen::Vector3d c1 = p + d;  // the map's end point of the sweep (queries.cpp)
  map::IndexBox bound;
  if (!bounding_box(p.cwiseMin(c1), p.cwiseMax(c1), h, &bound)) {
    return map::segment_collision(map, a_world, b_world, robot) == map::CollisionStatus::kFree;
  }
  if (count(bound) == 0) return true;  // the bound holds every voxel the sweep overlaps
  const Eigen::Vector3d mid_world = a_world + 0.5 * (b_world - a_world);
  if (!box_free(map, mid_world, robot)) return false;  // that box lies inside the sweep
  if (d.cwiseAbs().maxCoeff() <= kLeafLength_voxels || depth >= kMaxDepth) {
    return map::segment_collision(map, a_world, b_world, robot) == map::CollisionStatus::kFree;
  }
  return segment_free_grid(map, a_world, mid_world, h, robot, depth + 1) &&
         segment_free_grid(map, mid_world, b_world, h, robot, depth + 1);
}

}  // namespace ballast::mission

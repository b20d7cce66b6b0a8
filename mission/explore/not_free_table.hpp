#pragma once
// NotFreeTable — O(1) robot-box collision checks for the VE sampler: a summed-volume table (the 3-D form of Crow's
// summed-area table, "Summed-area tables for texture mapping", SIGGRAPH 1984) of the voxels that are *not free*
// (unknown or occupied) over one index box of the map, rebuilt once per VE iteration over the sampling box.
//
// Why: at 0.05 m a robot box with its margin covers 12 × 12 × 9 voxels and a 1.5 m swept edge several thousand;
// in a half-explored compartment about 90 % of VE's samples are rejected by such checks, which made them most of an
// iteration (docs/planning.md). With the table the number of not-free voxels in any index box is 8 look-ups, so
//   - a robot box check is O(1) and gives exactly map::box_collision(...) == kFree (unknown = not free);
//   - a swept-box check first counts the box bounding the whole sweep; if it is clean the edge is free. Otherwise
//     the segment is bisected: a piece whose robot box at its midpoint holds a not-free voxel is blocked (that box
//     lies inside the sweep); a clean bounding box clears a piece; a piece shorter than one voxel that is neither
//     is decided by map::segment_collision itself. The answer is map::segment_collision(...) == kFree: every step
//     is exact except that the sweep is split at computed midpoints, so a sweep that touches a not-free voxel within
//     rounding (≈ 1e-12 voxel) of a face may be decided either way.
// Counts are uint32 with wrap-around arithmetic: the inclusion–exclusion of eight prefix sums is exact modulo 2^32,
// and no box holds 2^32 voxels.
//
// Sized once (the constructor); build() and the queries never allocate. Queries outside the table's region fall back to
// the map's own checks, so the answers never depend on the region.
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "mission/map/grid.hpp"
#include "mission/map/queries.hpp"
#include "mission/map/voxel_map.hpp"

namespace ballast::mission {

class NotFreeTable {
 public:
  NotFreeTable() = default;
  /// Room for a region of nx × ny × nz voxels with (nx + 1)(ny + 1)(nz + 1) <= `capacity_entries` (4 B each).
  explicit NotFreeTable(std::size_t capacity_entries);

  /// Rebuilds the table over `region` ∩ the lattice from the map's current state. Returns false when that needs
  /// more counts than the capacity (or is empty); the table is then empty and every query falls back to the map's
  /// checks. Either way free_bounds() is computed.
  bool build(const map::VoxelMap& map, const map::IndexBox& region);
  /// Forgets the table (every query falls back to the map's checks).
  void clear() {
    region_ = {};
    free_bounds_ = {};
  }
  /// The smallest index box holding every free voxel of the last build's region (empty when none is free). A free
  /// robot box overlaps only free voxels, so its centre lies in this box shrunk by the half extents.
  [[nodiscard]] const map::IndexBox& free_bounds() const { return free_bounds_; }

  [[nodiscard]] bool built() const { return !region_.empty(); }
  [[nodiscard]] const map::IndexBox& region() const { return region_; }
  [[nodiscard]] std::size_t capacity_entries() const { return capacity_; }

  /// Not-free voxels in `box`. Precondition: built() and `box` inside region().
  [[nodiscard]] std::uint32_t count(const map::IndexBox& box) const;

  /// map::box_collision(map, center, robot) == kFree (unknown = not free, outside the map = not free).
  /// Precondition: `map` is the map of the last build() and unchanged since.
  [[nodiscard]] bool box_free(const map::VoxelMap& map, const Eigen::Vector3d& center_world_m,
                              const map::RobotBox& robot) const;
  /// map::segment_collision(map, from, to, robot) == kFree (see the header comment for the rounding caveat).
  /// Same precondition.
  [[nodiscard]] bool segment_free(const map::VoxelMap& map, const Eigen::Vector3d& from_world_m,
                                  const Eigen::Vector3d& to_world_m, const map::RobotBox& robot) const;

 private:
  /// Voxels the box (centre range [lo, hi] in grid coordinates, half extent h) overlaps with positive volume, as
  /// the map's swept-box check bounds them; false when they leave the region (the caller falls back).
  bool bounding_box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Eigen::Vector3d& h,
                    map::IndexBox* out) const;
  bool segment_free_grid(const map::VoxelMap& map, const Eigen::Vector3d& p, const Eigen::Vector3d& q,
                         const Eigen::Vector3d& h, const map::RobotBox& robot, int depth) const;
  [[nodiscard]] std::size_t at(std::int32_t x, std::int32_t y, std::int32_t z) const {
    return static_cast<std::size_t>(x) + sx_ * (static_cast<std::size_t>(y) + sy_ * static_cast<std::size_t>(z));
  }

  std::vector<std::uint32_t> sums_;  // sums_[at(x, y, z)]: not-free voxels in region-local [0, x) × [0, y) × [0, z)
  std::size_t capacity_ = 0;
  map::IndexBox region_;
  map::IndexBox free_bounds_;
  std::size_t sx_ = 0;  // nx + 1
  std::size_t sy_ = 0;  // ny + 1
};

}  // namespace ballast::mission

#pragma once
// The planners' map (DESIGN §1): a bounded, pre-allocated voxel grid with OctoMap's occupancy semantics,
// camera coverage (seen / viewing distance δ) and LiDAR point counts per voxel.
//
// Storage: flat arrays over the lattice of grid.hpp (x fastest), structure-of-arrays so each hot loop
// touches only what it needs — ray casting for queries reads one state byte per voxel:
//   state        1 B  known / occupied / seen bits (the planners' view; kState* below)
//   log-odds     4 B  float, as OcTreeNode, so updates are bit-for-bit OctoMap's arithmetic
//   view mm      2 B  smallest camera viewing distance δ in mm (0xFFFF: never seen)
//   sides        1 B  faces the camera saw the voxel through from within its side range (kFace* bits)
//   points       2 B  LiDAR returns that fell in the voxel (saturating), for ϱ
//   scan mark    1 B  per-scan scratch (miss / hit), zero between scans; written with plain stores while tracing
// = kBytesPerVoxel, plus 4 B per point of the largest scan (map.max_points_per_scan). All of it is allocated by
// create(); nothing after that allocates (proved in tests/unit/map with AllocationWindow).
//
// Threading: one writer. Queries are const and may run concurrently with each other, not with an update;
// the caller serialises (or queries a snapshot taken with copy_from(), which does not allocate).
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/geometry.hpp"
#include "core/lidar_scan.hpp"
#include "core/result.hpp"
#include "core/time.hpp"
#include "mission/map/grid.hpp"
#include "mission/map/map_config.hpp"
#include "mission/map/task_runner.hpp"

namespace ballast::map {

/// What a query answers for one place. Outside the lattice is its own answer, never undefined behaviour.
enum class Occupancy : std::uint8_t { kOutside, kUnknown, kFree, kOccupied };

const char* to_string(Occupancy o);

/// What one scan integration did. Counters are per scan; `ok()` is false only for a refused scan.
struct ScanStats {
  enum class Outcome : std::uint8_t {
    kIntegrated,
    kRejectedPoseNotFinite,  ///< sensor pose has NaN/inf or a zero quaternion
    kRejectedPoseOutside,    ///< sensor origin outside the map's lattice: nothing integrated
    kRejectedTooManyPoints,  ///< more points than map.max_points_per_scan (`capacity`)
  };
  Outcome outcome = Outcome::kIntegrated;
  TimeNs stamp_ns = 0;
  Eigen::Vector3d sensor_origin_world_m = Eigen::Vector3d::Zero();
  std::uint32_t points = 0;               ///< entries offered
  std::uint32_t returns_integrated = 0;   ///< returns within range whose voxel was marked occupied
  std::uint32_t returns_outside_map = 0;  ///< within range but beyond the lattice: free space to the edge only
  std::uint32_t carved_beyond_range = 0;  ///< farther than max_range_m: free space carved to max range
  std::uint32_t carved_no_return = 0;     ///< no return (NaN) in a valid column with a beam direction: carved
  std::uint32_t no_return_skipped = 0;    ///< no return and no carving (no direction, carving off, column lost)
  std::uint32_t dropped_invalid = 0;      ///< inf or partly-NaN coordinates: dropped
  std::uint32_t dropped_too_close = 0;    ///< closer than min_range_m: dropped
  std::uint32_t voxels_updated = 0;       ///< distinct voxels that received one log-odds update
  std::size_t capacity = 0;               ///< map.max_points_per_scan, for kRejectedTooManyPoints

  [[nodiscard]] bool ok() const { return outcome == Outcome::kIntegrated; }
  /// One line for a log (allocates; never call on the real-time path).
  [[nodiscard]] std::string describe() const;
};

class VoxelMap {
 public:
  static constexpr std::size_t kBytesPerVoxel = 11;
  static constexpr std::uint16_t kUnseenMm = 0xFFFF;
  // Bits of the state byte (state_bytes()).
  static constexpr std::uint8_t kStateKnown = 1U << 0;
  static constexpr std::uint8_t kStateOccupied = 1U << 1;  ///< only with kStateKnown
  static constexpr std::uint8_t kStateSeen = 1U << 2;      ///< seen by the camera from some distance
  /// Has held MapConfig::hold_after_returns LiDAR returns (only when that is > 0): an obstacle for the collision
  /// queries (queries.hpp) even when free. Derived from point_count(); kept through every occupancy update.
  static constexpr std::uint8_t kStateHeld = 1U << 3;
  static constexpr std::size_t kMaxTasks = 64;
  /// Voxel faces, by the axis and the side a ray enters through: face = 2·axis + (ray moving down that axis),
  /// i.e. 0 the −x face (entered moving +x), 1 the +x face, 2 −y, 3 +y, 4 −z, 5 +z. A thin plate inside one
  /// voxel shows the camera one face from each side: coverage per face tells them apart.
  static constexpr std::uint32_t kFaces = 6;

  /// Validates `config` (map_config.hpp) and allocates every buffer. The only call that allocates.
  static Result<VoxelMap> create(const MapConfig& config);

  [[nodiscard]] const GridGeometry& grid() const { return grid_; }
  [[nodiscard]] const MapConfig& config() const { return config_; }
  [[nodiscard]] std::size_t voxel_count() const { return grid_.voxel_count(); }
  /// Bytes held by the map's buffers (what create() allocated).
  [[nodiscard]] std::size_t memory_bytes() const;

  // ---- per-voxel state ------------------------------------------------------------------------------
  /// Precondition: v < voxel_count().
  [[nodiscard]] Occupancy occupancy(VoxelIndex v) const { return kOccupancyOfState[state_[v] & 3U]; }
  [[nodiscard]] Occupancy occupancy(const Index3& i) const {
    return grid_.in_bounds(i) ? occupancy(grid_.linear(i)) : Occupancy::kOutside;
  }
  [[nodiscard]] Occupancy occupancy_at(const Eigen::Vector3d& p_world_m) const {
    Index3 i;
    return grid_.index_of(p_world_m, &i) ? occupancy(grid_.linear(i)) : Occupancy::kOutside;
  }
  /// Log-odds of a known voxel (0 for an unknown one, which is where OctoMap starts a new node).
  [[nodiscard]] float log_odds(VoxelIndex v) const { return log_odds_[v]; }
  [[nodiscard]] double probability(VoxelIndex v) const;
  /// Smallest distance (m, mm precision) the camera saw the voxel from; +inf if never seen.
  [[nodiscard]] double view_distance_m(VoxelIndex v) const {
    return view_mm_[v] == kUnseenMm ? std::numeric_limits<double>::infinity() : 1e-3 * view_mm_[v];
  }
  [[nodiscard]] std::uint16_t view_distance_mm(VoxelIndex v) const { return view_mm_[v]; }
  /// Bit f set: the camera saw voxel v through its face f (kFaces) from within the side range.
  [[nodiscard]] std::uint8_t seen_faces(VoxelIndex v) const { return sides_[v]; }
  /// LiDAR returns that fell in the voxel over the map's life (saturates at 65535).
  [[nodiscard]] std::uint16_t point_count(VoxelIndex v) const { return points_[v]; }
  /// The state bytes (kState* bits), for planners' inner loops.
  [[nodiscard]] std::span<const std::uint8_t> state_bytes() const { return state_; }
  [[nodiscard]] std::span<const std::uint16_t> view_distances_mm() const { return view_mm_; }

  // ---- log-odds model (float, OctoMap's logodds()) ---------------------------------------------------
  [[nodiscard]] float hit_log_odds() const { return lo_hit_; }
  [[nodiscard]] float miss_log_odds() const { return lo_miss_; }
  [[nodiscard]] float clamp_min_log_odds() const { return lo_min_; }
  [[nodiscard]] float clamp_max_log_odds() const { return lo_max_; }
  [[nodiscard]] float threshold_log_odds() const { return lo_threshold_; }

  // ---- updates --------------------------------------------------------------------------------------
  /// Integrates one scan: `points_sensor` in the sensor frame (m; NaN = no return), the sensor pose in the
  /// world frame. Per scan, as OctoMap's insertPointCloud (OccupancyOcTreeBase::computeUpdate): every voxel a
  /// ray passes through before its end voxel is a miss, every end voxel of a return within max_range_m is a
  /// hit, a voxel that is both is a hit, and each voxel gets exactly one clamped log-odds update. Rays are
  /// walked with ray.hpp (clipped to the lattice). Returns beyond max range carve free space to max range.
  ///
  /// `beam_dirs_sensor` (optional, same length as the points, unit vectors) lets no-return pixels carve
  /// free space to no_return_carve_range_m; `column_valid` (optional, one byte per column, `columns` columns
  /// in image order) stops carving for lost columns. With `runner`, tracing and updating are split into
  /// tasks; the result is identical to the single-threaded one (misses are marked by all tasks, hits after
  /// all misses, and each marked voxel is then updated once; nothing depends on task order). Never allocates.
  /// Refused (nothing changes, see ScanStats): a non-finite pose, a sensor origin outside the lattice, more
  /// points than map.max_points_per_scan.
  ScanStats integrate_points(std::span<const Eigen::Vector3f> points_sensor, const Pose& sensor_pose_world,
                             TimeNs stamp_ns, TaskRunner* runner = nullptr,
                             std::span<const Eigen::Vector3f> beam_dirs_sensor = {},
                             std::span<const std::uint8_t> column_valid = {}, std::size_t columns = 0);
  /// The same for a LidarScan (core/lidar_scan.hpp): carving uses the scan's column_valid.
  ScanStats integrate_scan(const LidarScan& scan, const Pose& sensor_pose_world, TaskRunner* runner = nullptr,
                           std::span<const Eigen::Vector3f> beam_dirs_sensor = {});

  /// Sets a voxel's log-odds (clamped) and makes it known: priors (octomap_io.hpp) and tests.
  void set_log_odds(VoxelIndex v, float log_odds);
  /// Sets a voxel's LiDAR return count (restoring a saved map).
  void set_point_count(VoxelIndex v, std::uint16_t count) {
    points_[v] = count;
    note_points(v);
  }
  /// Whether the voxel has held hold_after_returns returns (always false when that is 0).
  [[nodiscard]] bool held(VoxelIndex v) const { return (state_[v] & kStateHeld) != 0; }
  /// Records that the camera saw voxel v from `distance_m`; keeps the minimum.
  void mark_seen(VoxelIndex v, double distance_m);
  /// Records that the camera saw voxel v through face `face` (< kFaces) from within the side range.
  void mark_face_seen(VoxelIndex v, std::uint32_t face) {
    sides_[v] = static_cast<std::uint8_t>(sides_[v] | (1U << face));
  }
  /// Every voxel back to unknown, unseen, no points. Keeps the memory.
  void clear();
  /// Camera coverage only (seen bits and δ) back to unseen.
  void clear_coverage();
  /// Copies another map of the same geometry and configuration without allocating; an error otherwise.
  Status copy_from(const VoxelMap& other);

 private:
  static constexpr Occupancy kOccupancyOfState[4] = {Occupancy::kUnknown, Occupancy::kFree, Occupancy::kUnknown,
                                                     Occupancy::kOccupied};
  struct ScanJob;
  struct alignas(64) TaskCounters {  // one cache line per task
    std::uint32_t returns_integrated = 0, returns_outside_map = 0, carved_beyond_range = 0, carved_no_return = 0,
                  no_return_skipped = 0, dropped_invalid = 0, dropped_too_close = 0;
    std::uint32_t voxels_updated = 0;
    IndexBox box;  // voxels the task's rays span
  };

  VoxelMap() = default;
  template <bool kConcurrent>
  void trace_range(const ScanJob& job, std::size_t begin, std::size_t end, TaskCounters& counters);
  void apply_slabs(const IndexBox& box, std::int32_t z_begin, std::int32_t z_end, TaskCounters& counters);
  void apply_voxel(VoxelIndex v, std::uint8_t mark);
  static void trace_task(void* context, std::size_t task);
  static void apply_task(void* context, std::size_t task);

  MapConfig config_;
  GridGeometry grid_;
  float lo_hit_ = 0, lo_miss_ = 0, lo_min_ = 0, lo_max_ = 0, lo_threshold_ = 0;
  std::uint32_t hold_after_returns_ = 0;
  void note_points(VoxelIndex v) {
    if (hold_after_returns_ == 0) return;
    state_[v] = static_cast<std::uint8_t>(points_[v] >= hold_after_returns_ ? (state_[v] | kStateHeld)
                                                                            : (state_[v] & ~kStateHeld));
  }
  std::vector<std::uint8_t> state_;
  std::vector<float> log_odds_;
  std::vector<std::uint16_t> view_mm_;
  std::vector<std::uint8_t> sides_;
  std::vector<std::uint16_t> points_;
  std::vector<std::uint8_t> marks_;     // per scan: 0, miss or hit
  std::vector<VoxelIndex> end_voxels_;  // per scan, per point: the voxel of a return (or none)
  std::vector<TaskCounters> task_counters_;
};

}  // namespace ballast::map

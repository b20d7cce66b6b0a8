#pragma once
// The planners' hot-path questions to the map (DESIGN §1: VE and GVI), all const on the map, allocation-free
// with caller-provided scratch (VoxelSet), safe to run concurrently on different scratch:
// - box_collision / segment_collision: robot-box status at a point and swept along a segment, exact on the
//   voxel lattice (every voxel the swept box overlaps is checked, each once);
// - volume_gain: the *unique* unknown voxels a sparse LiDAR ray set sees from a pose (GBPlanner VolumeGain,
//   de-duplicated);
// - visual_gain: the unseen occupied voxels of a surface subset V_C that the camera frustum sees within
//   δ_max, occlusion-aware (GVI VisualGain, Algorithm 1 line 4), returned as an index set for the greedy
//   set cover;
// - update_camera_coverage: the one writer here, marks what the camera saw (seen + minimum δ).
// Rays are walked with ray.hpp from the sensor position; a ray stops at the first occupied voxel (and at the
// first unknown one when the camera model says unknown occludes).
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "core/geometry.hpp"
#include "mission/map/grid.hpp"
#include "mission/map/sensor_models.hpp"
#include "mission/map/voxel_map.hpp"

namespace ballast::map {

/// A set of voxels of one map: insertion-ordered index list plus a membership bitset over the whole map.
/// Built once per map (allocates N/8 bytes + capacity × 4 bytes), then clear()/insert() never allocate;
/// clear() costs O(size()), not O(N).
class VoxelSet {
 public:
  VoxelSet() = default;
  /// A set for maps of `voxel_count` voxels holding up to `capacity` members.
  VoxelSet(std::size_t voxel_count, std::size_t capacity);
  /// Inserts v; false if it was already a member or the set is full (then overflowed() is true).
  bool insert(VoxelIndex v) {
    std::uint64_t& word = bits_[v >> 6];
    const std::uint64_t bit = std::uint64_t{1} << (v & 63U);
    if ((word & bit) != 0) return false;
    if (size_ == members_.size()) {
      overflowed_ = true;
      return false;
    }
    word |= bit;
    members_[size_++] = v;
    return true;
  }
  [[nodiscard]] bool contains(VoxelIndex v) const { return (bits_[v >> 6] >> (v & 63U) & 1U) != 0; }
  void clear();
  [[nodiscard]] std::size_t size() const { return size_; }
  [[nodiscard]] std::size_t capacity() const { return members_.size(); }
  [[nodiscard]] std::size_t voxel_count() const { return bits_.size() * 64; }
  [[nodiscard]] bool overflowed() const { return overflowed_; }
  [[nodiscard]] std::span<const VoxelIndex> indices() const { return {members_.data(), size_}; }

 private:
  std::vector<std::uint64_t> bits_;
  std::vector<VoxelIndex> members_;
  std::size_t size_ = 0;
  bool overflowed_ = false;
};

/// The surface subset V_C for inspection: which occupied voxels count, decided on the voxel centre.
/// A voxel is in V_C when (no include box is set, or its centre is in one of them) and its centre is in no
/// exclude box. Example: "everything but the floor band" = exclude_z_band(floor_z − 1, floor_z + 0.15).
/// Boxes are closed, world frame (m). At most kMaxBoxes of each kind; fixed size, copyable, no allocation.
class SurfaceFilter {
 public:
  static constexpr std::size_t kMaxBoxes = 16;

  /// Adds a box; false (and no change) when kMaxBoxes are set or the box is invalid.
  bool include(const Aabb& box_world);
  bool exclude(const Aabb& box_world);
  /// Excludes the horizontal band z_min_m <= z <= z_max_m everywhere (e.g. the floor, where the robot lands).
  bool exclude_z_band(double z_min_m, double z_max_m);
  /// true: an excluded voxel whose neighbour directly above is occupied is accepted after all (if an include
  /// box, when any, accepts it): structure standing on an excluded floor — the lowest voxels of a floor
  /// longitudinal's web or of a bracket — is not the floor plate, which has free space above it.
  void keep_risers(bool keep) { keep_risers_ = keep; }
  [[nodiscard]] bool keeps_risers() const { return keep_risers_; }
  [[nodiscard]] bool accepts(const Eigen::Vector3d& center_world_m, bool occupied_above = false) const;

 private:
  std::array<Aabb, kMaxBoxes> include_{};
  std::array<Aabb, kMaxBoxes> exclude_{};
  std::size_t include_count_ = 0;
  std::size_t exclude_count_ = 0;
  bool keep_risers_ = false;
};

// ---- collision ---------------------------------------------------------------------------------------------

/// The robot as an axis-aligned box (DESIGN §1: RMF-Owl 0.38 × 0.38 × 0.24 m) plus a margin on every side.
struct RobotBox {
  Eigen::Vector3d size_m{0.38, 0.38, 0.24};
  double margin_m = 0.1;
  [[nodiscard]] Eigen::Vector3d half_extents_m() const { return 0.5 * size_m + Eigen::Vector3d::Constant(margin_m); }
};

/// The box that holds `box` turned to any heading about z: its xy footprint grown to the footprint's
/// diagonal (a 0.38 m square body reaches 0.27 m from its centre at 45°, not 0.19 m), height and margin
/// unchanged. For paths flown with a free yaw (GVI turns the camera to each viewpoint's heading): the
/// axis-aligned box would leave only margin − 0.08 m to a wall the turning body swings towards.
[[nodiscard]] inline RobotBox any_heading(const RobotBox& box) {
  RobotBox out = box;
  const double diagonal = std::hypot(box.size_m.x(), box.size_m.y());
  out.size_m.x() = diagonal;
  out.size_m.y() = diagonal;
  return out;
}

/// The box the planners of free-yaw flight (VE flies with the yaw along its path, GVI turns to each viewpoint's
/// heading) check: any_heading with half the margin across — 0.05 m at 45° and 0.13 m square to a wall for the
/// RMF-Owl's 0.1 m; the whole margin across (0.74 m) does not pass the 1.0 m rings of web frames in a 2 m wide
/// compartment — and the whole margin in height (the turn is about z).
[[nodiscard]] inline RobotBox turning_box(const RobotBox& box) {
  RobotBox out = any_heading(box);
  const double half_margin = 0.5 * box.margin_m;
  out.size_m.z() += 2.0 * half_margin;
  out.margin_m = half_margin;
  return out;
}

/// Worst voxel under the box, in this priority: occupied, outside the map, unknown, free.
enum class CollisionStatus : std::uint8_t { kFree, kUnknown, kOutside, kOccupied };
const char* to_string(CollisionStatus s);

struct CollisionOptions {
  /// Unknown voxels count as free (optimistic planning). Outside the map is never free.
  bool unknown_is_free = false;
};

/// Status of the robot box centred at `center_world_m`. Voxels the box overlaps with positive volume count
/// (a box face lying on a voxel face does not touch the neighbour).
CollisionStatus box_collision(const VoxelMap& map, const Eigen::Vector3d& center_world_m, const RobotBox& robot,
                              const CollisionOptions& options = {});
/// Status of the box swept from `from` to `to` (its centre moves on the segment, axes fixed): every voxel the
/// swept volume overlaps, found analytically per voxel row. Returns at the first occupied voxel.
CollisionStatus segment_collision(const VoxelMap& map, const Eigen::Vector3d& from_world_m,
                                  const Eigen::Vector3d& to_world_m, const RobotBox& robot,
                                  const CollisionOptions& options = {});
/// Step clear: the nearest point to `from_world_m`, no farther than `max_distance_m`, where the box is free
/// (kFree under `options`), searched on a lattice of `step_m` around `from_world_m` in order of distance (ties in a
/// fixed order: deterministic). nullopt when no lattice point within reach is free. For a robot the map puts in
/// collision (tracking error, or new voxels mapped beside it): every planner refuses a start whose box overlaps the
/// map, and the shortest way out is the safest one. Allocates its candidate list (not for real-time tasks).
std::optional<Eigen::Vector3d> nearest_free_position(const VoxelMap& map, const Eigen::Vector3d& from_world_m,
                                                     const RobotBox& robot, double max_distance_m, double step_m,
                                                     const CollisionOptions& options = {});

// ---- gains ---------------------------------------------------------------------------------------------------

/// VolumeGain: fills `out` (cleared first) with the unique unknown voxels the rays see from `sensor_pose_world`
/// up to rays.range_m(), rays passing through free and unknown voxels and stopping at occupied ones. With
/// `region`, only voxels inside it count (GBPlanner counts within the local planning box). Returns out.size();
/// 0 when the pose is outside the map. Precondition: `out` was made for this map's voxel_count().
std::size_t volume_gain(const VoxelMap& map, const LidarRays& rays, const Pose& sensor_pose_world, VoxelSet& out,
                        const IndexBox* region = nullptr);

/// What "already seen" means for a voxel in the visual gain.
enum class SeenRule : std::uint8_t {
  kOwnMark,  ///< the voxel's own camera mark within δ_max
  /// ... or, as λ_C counts a surface (metrics.hpp, surface_view_distance_mm), a free face-neighbour the camera saw
  /// within δ_max looking towards the voxel: the surface it held then. A plate on a voxel boundary leaves its
  /// returns on both sides; the LiDAR frees the voxel in front the camera saw, and the one behind, unseen by its
  /// own mark, is the same surface (a later pass would otherwise fly to see it again and, the front voxel flipping
  /// back to occupied, not see it: sim18 K1's second pass saw 390 of the 1951 voxels it planned for).
  kSurface,
};

/// VisualGain: fills `out` (cleared first) with the occupied voxels in V_C (`filter`) not yet seen within
/// `delta_max_m` (by `rule`) that a camera at `camera_pose_world` would see first along one of its rays, with the
/// voxel centre within min(delta_max_m, max_range_m) of the camera. Returns out.size().
std::size_t visual_gain(const VoxelMap& map, const CameraRays& rays, const Pose& camera_pose_world, double delta_max_m,
                        const SurfaceFilter& filter, VoxelSet& out, SeenRule rule = SeenRule::kOwnMark);

/// VisualGain per voxel face: the same rays and tests as visual_gain, but an element is a face of an occupied
/// V_C voxel — v · VoxelMap::kFaces + the face the ray enters v through — not yet marked seen through that face
/// (VoxelMap::seen_faces; the side range of the coverage camera stands in for delta_max_m there). A 10 mm web
/// inside one voxel is then two elements, one per side, where visual_gain counts the voxel seen from either.
/// Precondition: `out` was made for voxel_count() · kFaces elements.
std::size_t visual_gain_faces(const VoxelMap& map, const CameraRays& rays, const Pose& camera_pose_world,
                              double delta_max_m, const SurfaceFilter& filter, VoxelSet& out);

struct CoverageStats {
  std::uint32_t rays = 0;
  std::uint32_t voxels_hit = 0;         ///< ray hits on occupied voxels within max range (not unique)
  std::uint32_t distance_improved = 0;  ///< hits that lowered a voxel's δ (first sightings included)
  bool pose_outside = false;            ///< camera outside the map: nothing marked
};

/// Camera coverage: marks every occupied voxel a ray of `rays` hits first within max_range_m as seen and keeps
/// its smallest viewing distance δ (camera position to voxel centre); within side_range_m it also marks the face
/// the ray entered the voxel through. Never allocates.
CoverageStats update_camera_coverage(VoxelMap& map, const CameraRays& rays, const Pose& camera_pose_world);

}  // namespace ballast::map

#include "mission/map/queries.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "mission/map/metrics.hpp"
#include "mission/map/ray.hpp"

namespace ballast::map {
namespace {

constexpr double kHalfDiagonal = 0.8660254037844386;  // sqrt(3) / 2, in voxels

bool inside_grid(const Eigen::Vector3d& g, const Index3& dims) {
  return g.x() >= 0 && g.y() >= 0 && g.z() >= 0 && g.x() < dims.x && g.y() < dims.y && g.z() < dims.z;
}

/// Walks the ray from `origin_grid` to `end_grid` (grid coordinates), clipped to the lattice, calling
/// visit(linear index, xyz[3]) until it returns false.
template <class Visit>
void cast_ray(const GridGeometry& grid, const Eigen::Vector3d& origin_grid, const Eigen::Vector3d& end_grid,
              Visit&& visit) {
  const Index3 dims = grid.dims();
  walk_linear_ray<true>(make_grid_ray(origin_grid, end_grid, &dims), grid.stride_y(), grid.stride_z(), visit);
}

double squared_distance_to_center(const Eigen::Vector3d& origin_grid, const std::int32_t cur[3]) {
  const double dx = cur[0] + 0.5 - origin_grid.x();
  const double dy = cur[1] + 0.5 - origin_grid.y();
  const double dz = cur[2] + 0.5 - origin_grid.z();
  return dx * dx + dy * dy + dz * dz;
}

/// The voxel directly above `idx` (at lattice index `cur`) is occupied (SurfaceFilter::keep_risers).
bool occupied_above(const GridGeometry& grid, const std::uint8_t* state, std::int64_t idx, const std::int32_t cur[3]) {
  if (cur[2] + 1 >= grid.dims().z) return false;
  return (state[idx + grid.stride_z()] & VoxelMap::kStateOccupied) != 0;
}

/// Tracks the voxel a ray walk came from, for the face it enters the next one through (VoxelMap::kFaces).
struct EntryFace {
  std::int32_t prev[3];
  explicit EntryFace(const Eigen::Vector3d& origin_grid)
      : prev{static_cast<std::int32_t>(std::floor(origin_grid.x())),
             static_cast<std::int32_t>(std::floor(origin_grid.y())),
             static_cast<std::int32_t>(std::floor(origin_grid.z()))} {}
  /// The face `cur` is entered through (the walk steps one axis at a time); then `cur` becomes the previous one.
  std::uint32_t step(const std::int32_t cur[3]) {
    std::uint32_t face = VoxelMap::kFaces;  // the walk's first voxel: no face
    for (std::uint32_t a = 0; a < 3; ++a) {
      if (cur[a] != prev[a] && face == VoxelMap::kFaces) face = 2 * a + (cur[a] < prev[a] ? 1U : 0U);
      prev[a] = cur[a];
    }
    return face;
  }
};

}  // namespace

// ---- VoxelSet ------------------------------------------------------------------------------------------------

VoxelSet::VoxelSet(std::size_t voxel_count, std::size_t capacity)
    : bits_((voxel_count + 63) / 64, 0), members_(capacity, 0) {}

void VoxelSet::clear() {
  for (std::size_t k = 0; k < size_; ++k) {
    const VoxelIndex v = members_[k];
    bits_[v >> 6] &= ~(std::uint64_t{1} << (v & 63U));
  }
  size_ = 0;
  overflowed_ = false;
}

// ---- SurfaceFilter --------------------------------------------------------------------------------------------

bool SurfaceFilter::include(const Aabb& box_world) {
  if (include_count_ == kMaxBoxes || !box_world.valid()) return false;
  include_[include_count_++] = box_world;
  return true;
}

bool SurfaceFilter::exclude(const Aabb& box_world) {
  if (exclude_count_ == kMaxBoxes || !box_world.valid()) return false;
  exclude_[exclude_count_++] = box_world;
  return true;
}

bool SurfaceFilter::exclude_z_band(double z_min_m, double z_max_m) {
  constexpr double kEverywhere = 1e12;
  return exclude({{-kEverywhere, -kEverywhere, z_min_m}, {kEverywhere, kEverywhere, z_max_m}});
}

bool SurfaceFilter::accepts(const Eigen::Vector3d& c, bool occupied_above) const {
  bool in = include_count_ == 0;
  for (std::size_t k = 0; k < include_count_ && !in; ++k) in = include_[k].contains(c);
  if (!in) return false;
  if (keep_risers_ && occupied_above) return true;
  for (std::size_t k = 0; k < exclude_count_; ++k) {
    if (exclude_[k].contains(c)) return false;
  }
  return true;
}

// ---- collision ----------------------------------------------------------------------------------------------

const char* to_string(CollisionStatus s) {
  switch (s) {
    case CollisionStatus::kFree:
      return "free";
    case CollisionStatus::kUnknown:
      return "unknown";
    case CollisionStatus::kOutside:
      return "outside";
    case CollisionStatus::kOccupied:
      return "occupied";
  }
  return "?";
}

namespace {

struct Interval {
  double lo;
  double hi;
  [[nodiscard]] bool empty() const { return !(lo <= hi); }
};

/// Parameters t in `t_range` at which the box (centre p + t d, half extent h, all in voxels) overlaps voxel n
/// ([n, n + 1]) on one axis with positive length.
Interval t_overlap(double p, double d, double h, std::int32_t n, Interval t_range) {
  const double a = n - p - h;        // overlap when t·d > a
  const double b = n + 1.0 - p + h;  // and t·d < b
  if (d == 0.0) return (a < 0.0 && 0.0 < b) ? t_range : Interval{1.0, 0.0};
  double t0 = a / d;
  double t1 = b / d;
  if (d < 0.0) std::swap(t0, t1);
  return {std::max(t_range.lo, t0), std::min(t_range.hi, t1)};
}

/// Voxel indices on one axis the box overlaps while t runs over `t_range` (open overlap: n < hi, n + 1 > lo).
void index_range(double p, double d, double h, Interval t_range, std::int32_t* n0, std::int32_t* n1) {
  const double c0 = p + t_range.lo * d;
  const double c1 = p + t_range.hi * d;
  const double lo = std::min(c0, c1) - h;
  const double hi = std::max(c0, c1) + h;
  *n0 = static_cast<std::int32_t>(std::floor(lo));
  *n1 = static_cast<std::int32_t>(std::ceil(hi)) - 1;
}

CollisionStatus swept_box(const VoxelMap& map, const Eigen::Vector3d& from_world, const Eigen::Vector3d& to_world,
                          const RobotBox& robot, const CollisionOptions& options) {
  const GridGeometry& grid = map.grid();
  if (!from_world.allFinite() || !to_world.allFinite()) return CollisionStatus::kOutside;
  const Eigen::Vector3d p = grid.to_grid(from_world);
  const Eigen::Vector3d d = grid.to_grid(to_world) - p;
  const Eigen::Vector3d h = robot.half_extents_m() * grid.inv_resolution();
  const Index3 dims = grid.dims();
  const std::int32_t n_max[3] = {dims.x - 1, dims.y - 1, dims.z - 1};
  const std::span<const std::uint8_t> state = map.state_bytes();
  bool unknown = false;
  bool outside = false;
  const Interval all{0.0, 1.0};

  auto clip = [&](int axis, std::int32_t* n0, std::int32_t* n1) {
    if (*n0 < 0 || *n1 > n_max[axis]) outside = true;
    *n0 = std::max(*n0, 0);
    *n1 = std::min(*n1, n_max[axis]);
  };

  std::int32_t z0 = 0, z1 = 0;
  index_range(p.z(), d.z(), h.z(), all, &z0, &z1);
  clip(2, &z0, &z1);
  for (std::int32_t z = z0; z <= z1; ++z) {
    const Interval tz = t_overlap(p.z(), d.z(), h.z(), z, all);
    if (tz.empty()) continue;
    std::int32_t y0 = 0, y1 = 0;
    index_range(p.y(), d.y(), h.y(), tz, &y0, &y1);
    clip(1, &y0, &y1);
    for (std::int32_t y = y0; y <= y1; ++y) {
      const Interval tzy = t_overlap(p.y(), d.y(), h.y(), y, tz);
      if (tzy.empty()) continue;
      std::int32_t x0 = 0, x1 = 0;
      index_range(p.x(), d.x(), h.x(), tzy, &x0, &x1);
      clip(0, &x0, &x1);
      if (x0 > x1) continue;
      const std::uint8_t* row = state.data() + grid.linear({x0, y, z});
      for (std::int32_t k = 0; k <= x1 - x0; ++k) {
        const std::uint8_t s = row[k];
        if ((s & (VoxelMap::kStateOccupied | VoxelMap::kStateHeld)) != 0) return CollisionStatus::kOccupied;
        if ((s & VoxelMap::kStateKnown) == 0) unknown = true;
      }
    }
  }
  if (outside) return CollisionStatus::kOutside;
  if (unknown && !options.unknown_is_free) return CollisionStatus::kUnknown;
  return CollisionStatus::kFree;
}

}  // namespace

CollisionStatus box_collision(const VoxelMap& map, const Eigen::Vector3d& center_world_m, const RobotBox& robot,
                              const CollisionOptions& options) {
  return swept_box(map, center_world_m, center_world_m, robot, options);
}

CollisionStatus segment_collision(const VoxelMap& map, const Eigen::Vector3d& from_world_m,
                                  const Eigen::Vector3d& to_world_m, const RobotBox& robot,
                                  const CollisionOptions& options) {
  return swept_box(map, from_world_m, to_world_m, robot, options);
}

std::optional<Eigen::Vector3d> nearest_free_position(const VoxelMap& map, const Eigen::Vector3d& from_world_m,
                                                     const RobotBox& robot, double max_distance_m, double step_m,
                                                     const CollisionOptions& options) {
  if (!from_world_m.allFinite() || !(step_m > 0.0) || !(max_distance_m >= 0.0) || !std::isfinite(max_distance_m)) {
    return std::nullopt;
  }
  const int n = static_cast<int>(std::floor(max_distance_m / step_m + 1e-9));
  struct Offset {
    double d2;
    int i, j, k;
  };
  std::vector<Offset> offsets;
  offsets.reserve(static_cast<std::size_t>(2 * n + 1) * (2 * n + 1) * (2 * n + 1));
  const double r2 = max_distance_m * max_distance_m + 1e-12;
  for (int k = -n; k <= n; ++k) {
    for (int j = -n; j <= n; ++j) {
      for (int i = -n; i <= n; ++i) {
        const double d2 = step_m * step_m * (i * i + j * j + k * k);
        if (d2 <= r2) offsets.push_back({d2, i, j, k});
      }
    }
  }
  // Nearest first; among equals, horizontal moves before vertical ones (k last), then a fixed lattice order.
  std::sort(offsets.begin(), offsets.end(), [](const Offset& a, const Offset& b) {
    if (a.d2 != b.d2) return a.d2 < b.d2;
    if (std::abs(a.k) != std::abs(b.k)) return std::abs(a.k) < std::abs(b.k);
    if (a.k != b.k) return a.k < b.k;
    if (a.j != b.j) return a.j < b.j;
    return a.i < b.i;
  });
  for (const Offset& o : offsets) {
    const Eigen::Vector3d p = from_world_m + step_m * Eigen::Vector3d(o.i, o.j, o.k);
    if (box_collision(map, p, robot, options) == CollisionStatus::kFree) return p;
  }
  return std::nullopt;
}

// ---- gains and coverage ---------------------------------------------------------------------------------------

std::size_t volume_gain(const VoxelMap& map, const LidarRays& rays, const Pose& sensor_pose_world, VoxelSet& out,
                        const IndexBox* region) {
  out.clear();
  const GridGeometry& grid = map.grid();
  const Eigen::Vector3d origin = grid.to_grid(sensor_pose_world.position);
  if (!origin.allFinite() || !inside_grid(origin, grid.dims())) return 0;
  const Eigen::Matrix3d rotation_grid =
      sensor_pose_world.orientation.normalized().toRotationMatrix() * (rays.range_m() * grid.inv_resolution());
  const std::uint8_t* state = map.state_bytes().data();
  for (const Eigen::Vector3f& dir : rays.directions_sensor()) {
    const Eigen::Vector3d end = origin + rotation_grid * dir.cast<double>();
    cast_ray(grid, origin, end, [&](std::int64_t idx, const std::int32_t cur[3]) {
      const std::uint8_t s = state[idx];
      if ((s & VoxelMap::kStateKnown) == 0) {
        if (region == nullptr || region->contains({cur[0], cur[1], cur[2]})) out.insert(static_cast<VoxelIndex>(idx));
        return true;
      }
      return (s & VoxelMap::kStateOccupied) == 0;
    });
  }
  return out.size();
}

namespace {

/// VisualGain's walk, shared by the per-voxel and the per-face gain: for each camera ray, the first occupied
/// voxel within min(delta_max_m, max range) of the camera whose centre `filter` accepts is passed to
/// hit(voxel, entry face) (kFaces for none); unknown voxels occlude when the model says so.
template <bool kEntryFace, class Hit>
std::size_t camera_first_hits(const VoxelMap& map, const CameraRays& rays, const Pose& camera_pose_world,
                              double delta_max_m, const SurfaceFilter& filter, VoxelSet& out, Hit&& hit) {
  out.clear();
  const GridGeometry& grid = map.grid();
  const Eigen::Vector3d origin = grid.to_grid(camera_pose_world.position);
  if (!origin.allFinite() || !inside_grid(origin, grid.dims()) || !(delta_max_m > 0.0)) return 0;
  const double limit = std::min(delta_max_m, rays.model().max_range_m) * grid.inv_resolution();  // voxels
  const double limit_sq = limit * limit;
  const bool unknown_occludes = rays.model().unknown_occludes;
  const Eigen::Matrix3d rotation_grid =
      camera_pose_world.orientation.normalized().toRotationMatrix() * (limit + kHalfDiagonal);
  const std::uint8_t* state = map.state_bytes().data();
  for (const Eigen::Vector3f& dir : rays.directions_camera()) {
    const Eigen::Vector3d end = origin + rotation_grid * dir.cast<double>();
    EntryFace entry(origin);
    // Inlined into the walk (the per-voxel call was a fifth of a GVI plan's time); the entry face only where the
    // hit needs it (visual_gain_faces).
    cast_ray(
        grid, origin, end, [&](std::int64_t idx, const std::int32_t cur[3]) __attribute__((always_inline)) {
          const std::uint32_t face = kEntryFace ? entry.step(cur) : VoxelMap::kFaces;
          const std::uint8_t s = state[idx];
          if ((s & VoxelMap::kStateOccupied) != 0) {
            if (squared_distance_to_center(origin, cur) <= limit_sq &&
                filter.accepts(grid.center_of(Index3{cur[0], cur[1], cur[2]}), occupied_above(grid, state, idx, cur))) {
              hit(static_cast<VoxelIndex>(idx), face);
            }
            return false;
          }
          return !((s & VoxelMap::kStateKnown) == 0 && unknown_occludes);
        });
  }
  return out.size();
}

}  // namespace

std::size_t visual_gain(const VoxelMap& map, const CameraRays& rays, const Pose& camera_pose_world, double delta_max_m,
                        const SurfaceFilter& filter, VoxelSet& out, SeenRule rule) {
  const double delta_max_mm = delta_max_m * 1000.0;
  const std::uint16_t* view_mm = map.view_distances_mm().data();
  const GridGeometry& grid = map.grid();
  return camera_first_hits<false>(map, rays, camera_pose_world, delta_max_m, filter, out,
                                  [&](VoxelIndex v, std::uint32_t /*face*/) {
                                    if (view_mm[v] != VoxelMap::kUnseenMm && view_mm[v] <= delta_max_mm) return;
                                    if (rule == SeenRule::kSurface) {
                                      const std::uint16_t mm = surface_view_distance_mm(map, grid.unlinear(v));
                                      if (mm != VoxelMap::kUnseenMm && mm <= delta_max_mm) return;
                                    }
                                    out.insert(v);
                                  });
}

std::size_t visual_gain_faces(const VoxelMap& map, const CameraRays& rays, const Pose& camera_pose_world,
                              double delta_max_m, const SurfaceFilter& filter, VoxelSet& out) {
  return camera_first_hits<true>(map, rays, camera_pose_world, delta_max_m, filter, out,
                                 [&](VoxelIndex v, std::uint32_t face) {
                                   if (face < VoxelMap::kFaces && (map.seen_faces(v) & (1U << face)) == 0) {
                                     out.insert(static_cast<VoxelIndex>(v * VoxelMap::kFaces + face));
                                   }
                                 });
}

CoverageStats update_camera_coverage(VoxelMap& map, const CameraRays& rays, const Pose& camera_pose_world) {
  CoverageStats stats;
  const GridGeometry& grid = map.grid();
  const Eigen::Vector3d origin = grid.to_grid(camera_pose_world.position);
  if (!origin.allFinite() || !inside_grid(origin, grid.dims())) {
    stats.pose_outside = true;
    return stats;
  }
  const double limit = rays.model().max_range_m * grid.inv_resolution();
  const double limit_sq = limit * limit;
  const bool unknown_occludes = rays.model().unknown_occludes;
  const Eigen::Matrix3d rotation_grid =
      camera_pose_world.orientation.normalized().toRotationMatrix() * (limit + kHalfDiagonal);
  const std::uint8_t* state = map.state_bytes().data();
  const double res = grid.resolution_m();
  const double side_range = rays.model().side_range_m > 0.0 ? rays.model().side_range_m : rays.model().max_range_m;
  const double side_limit_sq = side_range * grid.inv_resolution() * side_range * grid.inv_resolution();
  for (const Eigen::Vector3f& dir : rays.directions_camera()) {
    ++stats.rays;
    const Eigen::Vector3d end = origin + rotation_grid * dir.cast<double>();
    EntryFace entry(origin);
    cast_ray(grid, origin, end, [&](std::int64_t idx, const std::int32_t cur[3]) {
      const std::uint32_t face = entry.step(cur);
      const std::uint8_t s = state[idx];
      if ((s & VoxelMap::kStateOccupied) != 0) {
        const double d2 = squared_distance_to_center(origin, cur);
        if (d2 <= limit_sq) {
          const auto v = static_cast<VoxelIndex>(idx);
          const std::uint16_t before = map.view_distance_mm(v);
          map.mark_seen(v, std::sqrt(d2) * res);
          if (d2 <= side_limit_sq && face < VoxelMap::kFaces) map.mark_face_seen(v, face);
          ++stats.voxels_hit;
          if (map.view_distance_mm(v) < before) ++stats.distance_improved;
        }
        return false;
      }
      return !((s & VoxelMap::kStateKnown) == 0 && unknown_occludes);
    });
  }
  return stats;
}

}  // namespace ballast::map

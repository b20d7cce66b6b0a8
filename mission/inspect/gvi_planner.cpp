#include "mission/inspect/gvi_planner.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <string>

#include "mission/inspect/tour_flight.hpp"
#include "mission/tsp/solver.hpp"

namespace ballast::mission {
namespace {

bool is_free(map::CollisionStatus s) { return s == map::CollisionStatus::kFree; }

std::string field_error(const char* field, const char* rule, double value) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "gvi.%s must be %s, got %g", field, rule, value);
  return buf;
}

/// SplitMix64 (Steele, Lea & Flood, "Fast splittable pseudorandom number generators", OOPSLA 2014): the same
/// sequence on every standard library, which std::uniform_real_distribution does not promise.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31U);
  }
  /// Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11U) * 0x1.0p-53; }

 private:
  std::uint64_t state_;
};

/// Points per axis of a grid of spacing s centred in an interval of length `size` (at least one).
std::int32_t grid_count(double size_m, double spacing_m) {
  return size_m <= 0.0 ? 1 : static_cast<std::int32_t>(std::floor(size_m / spacing_m + 1e-9)) + 1;
}

/// Voxels of the lattice box overlapping a world box of `size_m`, at worst (one extra voxel per side).
std::size_t box_voxel_capacity(const Eigen::Vector3d& size_m, double resolution_m) {
  std::size_t n = 1;
  for (int k = 0; k < 3; ++k) n *= static_cast<std::size_t>(std::ceil(std::max(0.0, size_m[k]) / resolution_m)) + 2;
  return n;
}

/// Below this leg speed a viewpoint is a stop instead (turn in place, then go): about where crawling the leg
/// takes longer than braking, turning at guidance's 0.8 rad/s and accelerating again.
constexpr double kMinFlyThroughSpeedMps = 0.25;

Pose camera_pose(const Viewpoint& vp, const GviConfig& config) {
  return Pose::from_position_yaw(vp.position_enu_m, vp.yaw_rad).compose(config.body_to_camera);
}

}  // namespace

Status validate(const GviConfig& c) {
  auto bad = [](const char* field, const char* rule, double value) {
    return Status(Error{field_error(field, rule, value)});
  };
  if (!(c.box_margin_m >= 0.0) || !std::isfinite(c.box_margin_m)) return bad("box_margin_m", ">= 0", c.box_margin_m);
  if (std::isnan(c.max_height_m)) return bad("max_height_m", "a number (inf = no cap)", c.max_height_m);
  if (!(c.grid_spacing_m > 0.0) || !std::isfinite(c.grid_spacing_m)) {
    return bad("grid_spacing_m", "> 0", c.grid_spacing_m);
  }
  if (!(c.delta_min_m >= 0.0)) return bad("delta_min_m", ">= 0", c.delta_min_m);
  if (!(c.delta_max_m > c.delta_min_m) || !std::isfinite(c.delta_max_m)) {
    return bad("delta_max_m", "> delta_min_m and finite", c.delta_max_m);
  }
  if (!(c.min_horizontal_gradient >= 0.0 && c.min_horizontal_gradient <= 1.0)) {
    return bad("min_horizontal_gradient", "in [0, 1]", c.min_horizontal_gradient);
  }
  if (c.yaws_per_point < 1) return bad("yaws_per_point", ">= 1", static_cast<double>(c.yaws_per_point));
  if (!(c.cap_ring_spacing_m >= 0.0) || !std::isfinite(c.cap_ring_spacing_m) ||
      (c.cap_ring_spacing_m > 0.0 && c.cap_ring_spacing_m < 0.01)) {
    return bad("cap_ring_spacing_m", "0 or >= 0.01", c.cap_ring_spacing_m);
  }
  if (!(c.cap_ring_depth_m > 0.0) || !std::isfinite(c.cap_ring_depth_m)) {
    return bad("cap_ring_depth_m", "> 0", c.cap_ring_depth_m);
  }
  if (!(c.boundary_layer_step_m >= 0.001) || !std::isfinite(c.boundary_layer_step_m)) {
    return bad("boundary_layer_step_m", ">= 0.001", c.boundary_layer_step_m);
  }
  if (!(c.boundary_layer_refine_m == 0.0 || c.boundary_layer_refine_m >= 1e-4) ||
      !std::isfinite(c.boundary_layer_refine_m)) {
    return bad("boundary_layer_refine_m", "0 or >= 0.0001", c.boundary_layer_refine_m);
  }
  if (!(c.gain_distance_margin_m >= 0.0 && c.gain_distance_margin_m < c.delta_max_m)) {
    return bad("gain_distance_margin_m", "in [0, delta_max_m)", c.gain_distance_margin_m);
  }
  if (!(c.yaw_rate_radps >= 0.0) || !std::isfinite(c.yaw_rate_radps)) {
    return bad("yaw_rate_radps", ">= 0", c.yaw_rate_radps);
  }
  if (!(c.order_distance_weight >= 0.0) || !std::isfinite(c.order_distance_weight)) {
    return bad("order_distance_weight", ">= 0", c.order_distance_weight);
  }
  if (!(c.order_accel_mps2 >= 0.0) || !std::isfinite(c.order_accel_mps2)) {
    return bad("order_accel_mps2", ">= 0", c.order_accel_mps2);
  }
  if (!(c.nominal_speed_mps > 0.0) || !std::isfinite(c.nominal_speed_mps)) {
    return bad("nominal_speed_mps", "> 0", c.nominal_speed_mps);
  }
  if (!(c.robot.size_m.array() > 0.0).all() || !c.robot.size_m.allFinite()) {
    return bad("robot.size_m", "> 0 on every axis", c.robot.size_m.minCoeff());
  }
  if (!(c.robot.margin_m >= 0.0)) return bad("robot.margin_m", ">= 0", c.robot.margin_m);
  if (!c.body_to_camera.position.allFinite() || !c.body_to_camera.orientation.coeffs().allFinite() ||
      c.body_to_camera.orientation.norm() < 1e-9) {
    return Status(Error{"gvi.body_to_camera must be a finite pose with a non-zero quaternion"});
  }
  if (!(c.edge_range_m > 0.0) || !std::isfinite(c.edge_range_m)) return bad("edge_range_m", "> 0", c.edge_range_m);
  if (c.max_extension_samples < 0) {
    return bad("max_extension_samples", ">= 0", static_cast<double>(c.max_extension_samples));
  }
  if (c.relocate_passes < 0) return bad("relocate_passes", ">= 0", c.relocate_passes);
  if (c.relocate_passes > 0 && c.prune_seen_from_path) {
    // The pruning counted on what the legs see; relocated visits fly other legs.
    return Status(Error{"gvi.relocate_passes must be 0 with prune_seen_from_path"});
  }
  if (c.tsp_iterations < 0) return bad("tsp_iterations", ">= 0", static_cast<double>(c.tsp_iterations));
  if (c.tsp_time_ns <= 0) return bad("tsp_time_ns", "> 0", static_cast<double>(c.tsp_time_ns));
  if (!(c.corner_cut_m >= 0.0) || !std::isfinite(c.corner_cut_m)) return bad("corner_cut_m", ">= 0", c.corner_cut_m);
  if (c.corner_passes < 0 || c.corner_passes > 4) return bad("corner_passes", "in [0, 4]", c.corner_passes);
  if (!(c.corner_arc_visit_share >= 0.0 && c.corner_arc_visit_share <= 1.0)) {
    return bad("corner_arc_visit_share", "in [0, 1]", c.corner_arc_visit_share);
  }
  if (!(c.corner_arc_tolerance_m >= 0.0) || !std::isfinite(c.corner_arc_tolerance_m)) {
    return bad("corner_arc_tolerance_m", ">= 0", c.corner_arc_tolerance_m);
  }
  if (c.corner_arc_tolerance_m > 0.0 && c.corner_cut_m > 0.0 && c.corner_arc_visits != VisitArcs::kWiden) {
    // After round_gvi_corners a viewpoint is two cut points, not one waypoint the modes could find.
    return Status(Error{"gvi.corner_arc_visits must be kWiden with corner_cut_m > 0"});
  }
  if (!(c.corner_overshoot_m >= 0.0) || !std::isfinite(c.corner_overshoot_m)) {
    return bad("corner_overshoot_m", ">= 0", c.corner_overshoot_m);
  }
  if (c.refine_order_passes < 0) return bad("refine_order_passes", ">= 0", c.refine_order_passes);
  if (c.refine_order_neighbours < 1) return bad("refine_order_neighbours", ">= 1", c.refine_order_neighbours);
  if (c.refine_order_passes > 0) {
    if (Status g = validate(c.order_guidance); !g.ok()) return Status(Error{"gvi.order_" + g.error().message});
  }
  if (c.path_sample_min_hits < 1) return bad("path_sample_min_hits", ">= 1", c.path_sample_min_hits);
  if (!(c.path_sample_spacing_m > 0.0) || !std::isfinite(c.path_sample_spacing_m)) {
    return bad("path_sample_spacing_m", "> 0", c.path_sample_spacing_m);
  }
  if (!(c.viewpoint_dwell_s >= 0.0) || !std::isfinite(c.viewpoint_dwell_s)) {
    return bad("viewpoint_dwell_s", ">= 0", c.viewpoint_dwell_s);
  }
  return {};
}

GviConfig with_mission_settings(GviConfig c, double map_resolution_m) {
  // The camera turns to every viewpoint's heading on the way (map::turning_box: the axis-aligned box left 0.02 m
  // at 45°; with the whole margin across, exp3 K3's 1.0 m web-frame rings left 496 of 772 viewpoints unreachable).
  c.robot = map::turning_box(c.robot);
  c.delta_min_m = c.robot.half_extents_m().z() + 0.03;
  c.boundary_layers = true;
  c.boundary_layer_step_m = std::max(0.05, 0.5 * map_resolution_m);
  c.boundary_layer_refine_m = 0.005;
  // The top of a wall is in view only from a narrow ring under the cap (session 20: λ_C +0.6 to +2.2 points in
  // exp1–exp3, each mission shorter; sim18 within its noise).
  c.cap_ring_spacing_m = 0.2;
  c.yaws_per_point = 4;
  c.grid_spacing_m = 0.35;
  c.gain_distance_margin_m = 0.5 * std::sqrt(3.0) * map_resolution_m;
  // gains_by_face stays off: measured on sim18 K1 at 0.1 m (docs/planning.md) it buys +1.1 points of coverage
  // for 21 % more flight, where the ground truth's misses are mostly not a voxel's hidden second face.
  // Γ_v,min as an area: 0.05 m² of surface (20 voxels at 0.05 m): the long tail of viewpoints that add a few
  // voxels each costs more flight than it buys coverage; the residual pass picks up what is left.
  c.min_gain_voxels = static_cast<std::uint32_t>(std::ceil(0.05 / (map_resolution_m * map_resolution_m) - 1e-9));
  // Corners stay sharp (corner_cut_m 0): rounded (0.1 m, two passes, legs capped for 0.6 rad/s, 0.2 m overshoot
  // check) a sim18 K1 flight took 158.1 s for 174.3 s at 89.31 % for 88.29 %, but in exp2 the vehicle ran 0.3 m
  // off a rounded diagonal leg and passed 0.012 m from a wall longitudinal (docs/planning.md).
  c.yaw_rate_radps = 0.7;
  // Corner arcs stay guidance's own (corner_arc_tolerance_m 0; docs/planning.md, "Wider corner arcs"): widened at
  // the viewpoints, each second saved cost coverage at ≈ 11 s of flight per point (sim18 K1); widened between them
  // only, 1–3 % of a mission for a vehicle further off its path (the bench's largest cross-track 0.101 → 0.115 m,
  // exp2's closest approach 0.074 → 0.045 m).
  c.refine_order_passes = 20;
  c.stop_at_viewpoints = false;
  c.viewpoint_dwell_s = 0.0;
  return c;
}

map::Aabb inspection_box(const map::Aabb& prior, const GviConfig& config) {
  map::Aabb box = prior.inflated(config.box_margin_m);
  box.max_m.z() = std::min(box.max_m.z(), config.max_height_m);
  return box;
}

map::Aabb gain_box(const map::Aabb& prior, const GviConfig& config) { return prior.inflated(config.box_margin_m); }

map::Aabb esdf_region(const map::Aabb& box, const GviConfig& config) { return box.inflated(config.delta_max_m); }

// ---- line 1 ---------------------------------------------------------------------------------------------

namespace {

/// Line 1's test of one point: Ok → the viewpoint with its heading; otherwise the stat it was rejected for.
enum class PointVerdict : std::uint8_t { kKept, kDistance, kCollision };

PointVerdict judge_point(const map::VoxelMap& map, const map::Esdf& esdf, const Eigen::Vector3d& p,
                         const Eigen::Vector2d& centre_xy, const GviConfig& config, Viewpoint& vp) {
  const map::Esdf::Sample d = esdf.sample(p);
  if (!d.valid || !(d.distance_m >= config.delta_min_m && d.distance_m <= config.delta_max_m)) {
    return PointVerdict::kDistance;
  }
  if (!is_free(map::box_collision(map, p, config.robot))) return PointVerdict::kCollision;
  vp = Viewpoint{};
  vp.position_enu_m = p;
  vp.clearance_m = d.distance_m;
  // The ESDF gradient points away from the nearest obstacle: the camera looks the other way.
  const Eigen::Vector2d toward = -d.gradient.head<2>();
  const double g = d.gradient.norm();
  if (g > 0.0 && toward.norm() >= config.min_horizontal_gradient * g) {
    vp.yaw_rad = std::atan2(toward.y(), toward.x());
  } else {
    // Nearest surface straight above or below: face the nearer walls, away from the box centre.
    const Eigen::Vector2d outward = p.head<2>() - centre_xy;
    vp.yaw_rad = outward.squaredNorm() > 0.0 ? std::atan2(outward.y(), outward.x()) : 0.0;
    vp.yaw_from_gradient = false;
  }
  return PointVerdict::kKept;
}

void push_headings(const Viewpoint& vp, const GviConfig& config, ViewpointStats& stats, std::vector<Viewpoint>& out) {
  if (!vp.yaw_from_gradient) ++stats.fallback_yaw;
  out.push_back(vp);
  for (std::int32_t k = 1; k < config.yaws_per_point; ++k) {
    Viewpoint extra = vp;
    extra.yaw_rad = wrap_angle_rad(vp.yaw_rad + 2.0 * std::numbers::pi * k / config.yaws_per_point);
    out.push_back(extra);
  }
}

/// The heights a boundary layer's walk tries, in its order (direction −1: down from Bⁱ's top, +1: up from its
/// bottom): every `boundary_layer_step_m` from the start, and — for the ceiling layer, with
/// `boundary_layer_refine_m` — also every height where the robot box's top lies 1 µm under a voxel face, and every
/// height 1 µm farther than δ_min under a voxel centre. (The floor layer keeps the step's heights: its lowest point
/// is not its best view — exp1 K1 lost 1.2 points of coverage with it refined too, session 13.) The box's verdict on
/// the map changes only where its top crosses a voxel face (walking down), and the ESDF (distances to voxel centres)
/// passes δ_min under a flat ceiling at the second: so a window narrower than the step (between a wall's longitudinal
/// below and the ceiling's above, say) is not stepped over whichever of the two bounds it from above. (A window
/// whose δ_min bound is a voxel off to the side falls between those heights and is found only if it holds one.)
std::vector<double> layer_heights(const map::Aabb& box, double resolution_m, const GviConfig& config, int direction) {
  const double step = config.boundary_layer_step_m;
  const double lo = box.min_m.z();
  const double hi = box.max_m.z();
  std::vector<double> out;
  const auto steps = static_cast<std::int64_t>(std::floor((hi - lo) / step + 1e-9));
  for (std::int64_t k = 0; k <= steps; ++k)
    out.push_back(direction < 0 ? hi - step * static_cast<double>(k) : lo + step * static_cast<double>(k));
  if (config.boundary_layer_refine_m > 0.0 && resolution_m > 0.0 && direction < 0) {
    const double hz = config.robot.half_extents_m().z();
    // The centre with the box's top on a voxel face (k · res), and δ_min under a voxel centre ((k + ½) · res).
    const double face_offset = -hz - 1e-6;
    const double centre_offset = 0.5 * resolution_m - config.delta_min_m - 1e-6;
    for (const double offset : {face_offset, centre_offset}) {
      const auto first_key = static_cast<std::int64_t>(std::floor((lo - offset) / resolution_m));
      const auto last_key = static_cast<std::int64_t>(std::ceil((hi - offset) / resolution_m));
      for (std::int64_t k = first_key; k <= last_key; ++k) {
        const double z = static_cast<double>(k) * resolution_m + offset;
        if (z >= lo && z <= hi) out.push_back(z);
      }
    }
  }
  if (direction < 0) {
    std::sort(out.begin(), out.end(), std::greater<>());
  } else {
    std::sort(out.begin(), out.end());
  }
  out.erase(std::unique(out.begin(), out.end(), [](double a, double b) { return std::abs(a - b) < 1e-9; }), out.end());
  return out;
}

/// A boundary-layer point `kept`, the walk's next height after `rejected_z`, which line 1 refused: bisects
/// between the two (the same xy) while they are more than `config.boundary_layer_refine_m` apart and keeps the
/// point nearest `rejected_z` that line 1 keeps. Returns whether it moved.
bool refine_layer_point(const map::VoxelMap& map, const map::Esdf& esdf, const Eigen::Vector2d& centre_xy,
                        const GviConfig& config, double rejected_z, Viewpoint& kept) {
  if (!(config.boundary_layer_refine_m > 0.0)) return false;
  double good = kept.position_enu_m.z();
  double bad = rejected_z;
  bool moved = false;
  Viewpoint vp;
  for (int i = 0; i < 64 && std::abs(bad - good) > config.boundary_layer_refine_m; ++i) {
    const double mid = 0.5 * (good + bad);
    const Eigen::Vector3d p(kept.position_enu_m.x(), kept.position_enu_m.y(), mid);
    if (judge_point(map, esdf, p, centre_xy, config, vp) == PointVerdict::kKept) {
      kept = vp;
      good = mid;
      moved = true;
    } else {
      bad = mid;
    }
  }
  return moved;
}

/// GviConfig::cap_ring_spacing_m: the ring under a capped Bⁱ's top, wall by wall (south, east, north, west), line
/// by line outwards from δ_min, point by point along the wall: a fixed order, so the plan is reproducible.
void add_cap_ring(const map::VoxelMap& map, const map::Esdf& esdf, const map::Aabb& box,
                  const Eigen::Vector2d& centre_xy, const GviConfig& config, ViewpointStats& stats,
                  std::vector<Viewpoint>& out) {
  const double s = config.cap_ring_spacing_m;
  if (!(s > 0.0) || !std::isfinite(config.max_height_m) || box.max_m.z() < config.max_height_m - 1e-9) return;
  const std::vector<double> heights = layer_heights(box, map.grid().resolution_m(), config, -1);
  const double top = box.max_m.z();
  const Eigen::Vector2d lo = box.min_m.head<2>() + Eigen::Vector2d::Constant(config.box_margin_m);
  const Eigen::Vector2d hi = box.max_m.head<2>() - Eigen::Vector2d::Constant(config.box_margin_m);
  struct Wall {
    int along;          // the axis the wall runs along
    double plane;       // its coordinate on the other axis
    double inward;      // +1 / −1: the room's side of it
    double facing_rad;  // the heading that looks at it square on
  };
  const Wall walls[4] = {{0, lo.y(), +1.0, -0.5 * std::numbers::pi},
                         {1, hi.x(), -1.0, 0.0},
                         {0, hi.y(), -1.0, 0.5 * std::numbers::pi},
                         {1, lo.x(), +1.0, std::numbers::pi}};
  Viewpoint vp;
  for (const Wall& w : walls) {
    const int across = 1 - w.along;
    const double a0 = box.min_m[w.along];
    const auto n_along = static_cast<std::int64_t>(std::floor((box.max_m[w.along] - a0) / s + 1e-9));
    for (double d = config.delta_min_m; d <= config.delta_max_m + 1e-9; d += s) {
      for (std::int64_t i = 0; i <= n_along; ++i) {
        Eigen::Vector3d p;
        p[w.along] = a0 + s * static_cast<double>(i);
        p[across] = w.plane + w.inward * d;
        for (std::size_t k = 0; k < heights.size() && heights[k] >= top - config.cap_ring_depth_m; ++k) {
          p.z() = heights[k];
          ++stats.boundary_points_tried;
          if (judge_point(map, esdf, p, centre_xy, config, vp) != PointVerdict::kKept) continue;
          if (k > 0) refine_layer_point(map, esdf, centre_xy, config, heights[k - 1], vp);
          vp.yaw_rad = w.facing_rad;  // the ring's own heading, not the fallback rule's
          vp.yaw_from_gradient = true;
          out.push_back(vp);
          ++stats.cap_ring_points;
          break;
        }
      }
    }
  }
}

/// Line 1's grid and, with boundary_layers, its ceiling, floor and staggered layers (generate_viewpoints).
ViewpointStats grid_and_layers(const map::VoxelMap& map, const map::Esdf& esdf, const map::Aabb& box,
                               const GviConfig& config, std::vector<Viewpoint>& out) {
  ViewpointStats stats;
  out.clear();
  if (!box.valid()) return stats;
  const double s = config.grid_spacing_m;
  const Eigen::Vector3d size = box.size_m();
  const Eigen::Vector3d centre = 0.5 * (box.min_m + box.max_m);
  std::int32_t n[3];
  Eigen::Vector3d first;
  for (int k = 0; k < 3; ++k) {
    n[k] = grid_count(size[k], s);
    first[k] = centre[k] - 0.5 * s * (n[k] - 1);
  }
  const Eigen::Vector2d centre_xy = centre.head<2>();
  const auto columns = static_cast<std::size_t>(n[0]) * static_cast<std::size_t>(n[1]);
  // Per xy column, the lowest and highest kept grid height (for the boundary layers).
  std::vector<double> low_z(config.boundary_layers ? columns : 0, std::numeric_limits<double>::infinity());
  std::vector<double> high_z(config.boundary_layers ? columns : 0, -std::numeric_limits<double>::infinity());
  Viewpoint vp;
  for (std::int32_t z = 0; z < n[2]; ++z) {
    for (std::int32_t y = 0; y < n[1]; ++y) {
      for (std::int32_t x = 0; x < n[0]; ++x) {
        ++stats.grid_points;
        const Eigen::Vector3d p = first + s * Eigen::Vector3d(x, y, z);
        const PointVerdict verdict = judge_point(map, esdf, p, centre_xy, config, vp);
        if (verdict == PointVerdict::kDistance) ++stats.rejected_distance;
        if (verdict == PointVerdict::kCollision) ++stats.rejected_collision;
        if (verdict != PointVerdict::kKept) continue;
        push_headings(vp, config, stats, out);
        if (config.boundary_layers) {
          const std::size_t col =
              static_cast<std::size_t>(x) + static_cast<std::size_t>(n[0]) * static_cast<std::size_t>(y);
          low_z[col] = std::min(low_z[col], p.z());
          high_z[col] = std::max(high_z[col], p.z());
        }
      }
    }
  }
  if (!config.boundary_layers) return stats;
  // Boundary layers: per column, walk down from Bⁱ's top (up from its bottom) to the first point line 1 keeps.
  // Ceiling layer first, then the floor layer, each x fastest then y: a fixed order, so the plan is reproducible.
  const double step = config.boundary_layer_step_m;
  for (const int direction : {-1, +1}) {
    const std::vector<double> heights = layer_heights(box, map.grid().resolution_m(), config, direction);
    for (std::int32_t y = 0; y < n[1]; ++y) {
      for (std::int32_t x = 0; x < n[0]; ++x) {
        const std::size_t col =
            static_cast<std::size_t>(x) + static_cast<std::size_t>(n[0]) * static_cast<std::size_t>(y);
        for (std::size_t k = 0; k < heights.size(); ++k) {
          const Eigen::Vector3d p(first.x() + s * x, first.y() + s * y, heights[k]);
          // Stop where the grid already has a point within half a spacing (or the other layer's side is reached).
          if (direction < 0 && p.z() <= high_z[col] + 0.5 * s) break;
          if (direction > 0 && p.z() >= low_z[col] - 0.5 * s) break;
          ++stats.boundary_points_tried;
          if (judge_point(map, esdf, p, centre_xy, config, vp) != PointVerdict::kKept) continue;
          if (direction < 0 && k > 0 && refine_layer_point(map, esdf, centre_xy, config, heights[k - 1], vp)) {
            ++stats.boundary_points_refined;
          }
          push_headings(vp, config, stats, out);
          ++stats.boundary_points;
          // A column with no grid point gets one layer point only, from the ceiling side.
          if (direction < 0) {
            high_z[col] = std::max(high_z[col], vp.position_enu_m.z());
            low_z[col] = std::min(low_z[col], vp.position_enu_m.z());
          }
          break;
        }
      }
    }
  }
  if (!config.boundary_layer_staggered) return stats;
  const std::vector<double> ceiling_heights = layer_heights(box, map.grid().resolution_m(), config, -1);
  // The staggered ceiling layer: the same walk down from Bⁱ's top on the columns half a spacing off the grid in
  // x and y (the centres of the grid's cells), no lower than the highest point of the four columns around it —
  // ceiling plate between longitudinals is seen within δ_max only from close under it, and one layer point per
  // column of the 0.35 m grid leaves strips of it unseen.
  for (std::int32_t y = 0; y + 1 < n[1]; ++y) {
    for (std::int32_t x = 0; x + 1 < n[0]; ++x) {
      double floor_z = -std::numeric_limits<double>::infinity();
      for (const std::int32_t dy : {0, 1}) {
        for (const std::int32_t dx : {0, 1}) {
          const std::size_t col =
              static_cast<std::size_t>(x + dx) + static_cast<std::size_t>(n[0]) * static_cast<std::size_t>(y + dy);
          floor_z = std::max(floor_z, high_z[col]);
        }
      }
      for (std::size_t k = 0; k < ceiling_heights.size(); ++k) {
        const Eigen::Vector3d p(first.x() + s * (x + 0.5), first.y() + s * (y + 0.5), ceiling_heights[k]);
        if (p.z() < floor_z - 0.5 * step) break;  // the neighbours' own height is still the layer
        ++stats.boundary_points_tried;
        if (judge_point(map, esdf, p, centre_xy, config, vp) != PointVerdict::kKept) continue;
        if (k > 0 && refine_layer_point(map, esdf, centre_xy, config, ceiling_heights[k - 1], vp)) {
          ++stats.boundary_points_refined;
        }
        push_headings(vp, config, stats, out);
        ++stats.boundary_points;
        break;
      }
    }
  }
  return stats;
}

}  // namespace

ViewpointStats generate_viewpoints(const map::VoxelMap& map, const map::Esdf& esdf, const map::Aabb& box,
                                   const GviConfig& config, std::vector<Viewpoint>& out) {
  ViewpointStats stats = grid_and_layers(map, esdf, box, config, out);
  // The cap ring last, with or without the boundary layers (its walk is theirs, not their points).
  if (box.valid()) add_cap_ring(map, esdf, box, 0.5 * (box.min_m + box.max_m).head<2>(), config, stats, out);
  return stats;
}

// ---- line 2 ---------------------------------------------------------------------------------------------

VertexId build_graph(const map::VoxelMap& map, std::span<const Viewpoint> viewpoints,
                     const Eigen::Vector3d& robot_position_enu_m, const GviConfig& config, InspectionGraph& graph) {
  graph.clear();
  graph.reserve(viewpoints.size() + 1 + static_cast<std::size_t>(config.max_extension_samples));
  const VertexId robot = graph.add_vertex(robot_position_enu_m, VertexKind::kRobot);
  for (std::size_t i = 0; i < viewpoints.size(); ++i) {
    const auto vi = static_cast<std::int32_t>(i);
    // Headings of one grid point are consecutive and share its vertex.
    const bool same_point = i > 0 && viewpoints[i].position_enu_m == viewpoints[i - 1].position_enu_m;
    const VertexId v = same_point ? graph.vertex_of_viewpoint(vi - 1)
                                  : graph.add_vertex(viewpoints[i].position_enu_m, VertexKind::kViewpoint, vi);
    graph.set_vertex_of_viewpoint(vi, v);
  }
  const double rho_sq = config.edge_range_m * config.edge_range_m;
  const auto n = static_cast<VertexId>(graph.vertex_count());
  for (VertexId a = 0; a < n; ++a) {
    const Eigen::Vector3d& pa = graph.position(a);
    for (VertexId b = a + 1; b < n; ++b) {
      const Eigen::Vector3d& pb = graph.position(b);
      if ((pa - pb).squaredNorm() > rho_sq) continue;
      if (is_free(map::segment_collision(map, pa, pb, config.robot))) graph.add_edge(a, b);
    }
  }
  if (graph.edges(robot).empty()) {
    // After a flight the robot may stand within its margin of a surface (tracking error at the last viewpoint):
    // its own edges may then leave with the bare box, away into space where the margin holds again (the far end
    // is a viewpoint, free with the margin).
    map::RobotBox bare = config.robot;
    bare.margin_m = 0.0;
    for (VertexId b = 1; b < n; ++b) {
      const Eigen::Vector3d& pb = graph.position(b);
      if ((robot_position_enu_m - pb).squaredNorm() > rho_sq) continue;
      if (is_free(map::segment_collision(map, robot_position_enu_m, pb, bare))) graph.add_edge(robot, b);
    }
  }
  return robot;
}

// ---- line 3 ---------------------------------------------------------------------------------------------

ExtensionStats extend_graph(const map::VoxelMap& map, const map::Aabb& box, const GviConfig& config,
                            VertexId robot_vertex, InspectionGraph& graph, std::vector<std::uint8_t>& reachable) {
  ExtensionStats stats;
  Components components;
  components.reset(graph.vertex_count());
  std::int32_t viewpoint_count = 0;
  for (VertexId v = 0; v < static_cast<VertexId>(graph.vertex_count()); ++v) {
    if (graph.kind(v) == VertexKind::kViewpoint) {
      components.mark(v);
      ++viewpoint_count;
    }
    for (const GraphEdge& e : graph.edges(v)) components.unite(v, e.to);
  }
  const double rho_sq = config.edge_range_m * config.edge_range_m;
  SplitMix64 rng(config.seed);
  const Eigen::Vector3d size = box.size_m();
  struct Candidate {
    double distance_sq;
    VertexId vertex;
  };
  std::vector<Candidate> candidates;
  std::vector<std::int32_t> joined_roots;
  while (components.marked_in(robot_vertex) < viewpoint_count && stats.samples_drawn < config.max_extension_samples &&
         box.valid()) {
    ++stats.samples_drawn;
    const Eigen::Vector3d p =
        box.min_m + Eigen::Vector3d(rng.uniform() * size.x(), rng.uniform() * size.y(), rng.uniform() * size.z());
    if (!is_free(map::box_collision(map, p, config.robot))) continue;
    candidates.clear();
    for (VertexId v = 0; v < static_cast<VertexId>(graph.vertex_count()); ++v) {
      const double d_sq = (graph.position(v) - p).squaredNorm();
      if (d_sq <= rho_sq && d_sq > 0.0) candidates.push_back({d_sq, v});
    }
    if (candidates.empty()) continue;
    std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
      return a.distance_sq < b.distance_sq || (a.distance_sq == b.distance_sq && a.vertex < b.vertex);
    });
    // The nearest free edge to each component: what joining components needs, with few collision checks.
    joined_roots.clear();
    VertexId sample = kNoVertex;
    for (const Candidate& c : candidates) {
      const std::int32_t root = components.find(c.vertex);
      if (std::find(joined_roots.begin(), joined_roots.end(), root) != joined_roots.end()) continue;
      if (!is_free(map::segment_collision(map, p, graph.position(c.vertex), config.robot))) continue;
      if (sample == kNoVertex) {
        sample = graph.add_vertex(p, VertexKind::kSample);
        components.add(false);
      }
      graph.add_edge(sample, c.vertex);
      joined_roots.push_back(root);
    }
    if (sample == kNoVertex) continue;
    ++stats.samples_added;
    for (const GraphEdge& e : graph.edges(sample)) components.unite(sample, e.to);
  }
  stats.connected = components.marked_in(robot_vertex) == viewpoint_count;
  const std::int32_t robot_root = components.find(robot_vertex);
  reachable.assign(graph.viewpoint_count(), 0);
  for (std::size_t i = 0; i < graph.viewpoint_count(); ++i) {
    const bool ok = components.find(graph.vertex_of_viewpoint(static_cast<std::int32_t>(i))) == robot_root;
    reachable[i] = ok ? 1 : 0;
    stats.viewpoints_unreachable += ok ? 0 : 1;
  }
  return stats;
}

// ---- line 4 ---------------------------------------------------------------------------------------------

GainScratch::GainScratch(std::size_t voxel_count, std::size_t camera_rays, std::size_t max_box_voxels)
    : visible_(voxel_count, camera_rays),
      element_of_local_(max_box_voxels, -1),
      voxel_count_(voxel_count),
      camera_rays_(camera_rays) {
  touched_.reserve(max_box_voxels / 8);
  members_.reserve(camera_rays);
}

namespace {

// One viewpoint's VisualGain into `visible` (cleared by the query).
void gain_of(const map::VoxelMap& map, const map::CameraRays& rays, const map::SurfaceFilter& vc,
             const Viewpoint& viewpoint, const GviConfig& config, map::VoxelSet& visible) {
  const Pose camera = camera_pose(viewpoint, config);
  const double within_m = config.delta_max_m - config.gain_distance_margin_m;
  if (config.gains_by_face) {
    map::visual_gain_faces(map, rays, camera, within_m, vc, visible);
  } else {
    map::visual_gain(map, rays, camera, within_m, vc, visible, config.gain_seen_rule);
  }
}

struct ParallelGains {
  const map::VoxelMap* map;
  const map::CameraRays* rays;
  const map::SurfaceFilter* vc;
  std::span<const Viewpoint> viewpoints;
  std::span<const std::uint8_t> active;
  const GviConfig* config;
  map::VoxelSet* first;                // task 0's set: the scratch's own
  std::vector<map::VoxelSet>* others;  // task t's: others[t - 1]
  std::vector<std::vector<map::VoxelIndex>>* hits;
  std::size_t tasks;

  static void run(void* context, std::size_t task) {
    const auto& job = *static_cast<const ParallelGains*>(context);
    map::VoxelSet& visible = task == 0 ? *job.first : (*job.others)[task - 1];
    for (std::size_t i = task; i < job.viewpoints.size(); i += job.tasks) {
      std::vector<map::VoxelIndex>& out = (*job.hits)[i];
      out.clear();
      if (i >= job.active.size() || job.active[i] == 0) continue;
      gain_of(*job.map, *job.rays, *job.vc, job.viewpoints[i], *job.config, visible);
      out.assign(visible.indices().begin(), visible.indices().end());
    }
  }
};

}  // namespace

void compute_visual_gains(const map::VoxelMap& map, const map::CameraRays& rays, const map::SurfaceFilter& vc,
                          const map::Aabb& box, std::span<const Viewpoint> viewpoints,
                          std::span<const std::uint8_t> active, const GviConfig& config, GainScratch& scratch,
                          CoverSets& out, std::vector<map::VoxelIndex>* element_voxels, map::TaskRunner* runner) {
  out.clear();
  if (element_voxels != nullptr) element_voxels->clear();
  for (const std::uint32_t local : scratch.touched_) scratch.element_of_local_[local] = -1;
  scratch.touched_.clear();
  const map::GridGeometry& grid = map.grid();
  const map::IndexBox ibox = grid.index_box_of(box);
  const std::uint32_t per_voxel = config.gains_by_face ? map::VoxelMap::kFaces : 1U;
  assert(scratch.visible_.voxel_count() >= map.voxel_count() * per_voxel);
  assert(ibox.voxel_count() * per_voxel <= scratch.element_of_local_.size());
  const map::Index3 d = ibox.dims();
  std::uint32_t next_element = 0;
  // The rays in parallel (each viewpoint's hits kept), the numbering below in viewpoint order either way.
  const std::size_t tasks = runner != nullptr ? std::min(runner->concurrency(), viewpoints.size()) : 1;
  const bool parallel = tasks > 1 && !ibox.empty();
  if (parallel) {
    while (scratch.worker_visible_.size() + 1 < tasks) {
      scratch.worker_visible_.emplace_back(scratch.voxel_count_, scratch.camera_rays_);
    }
    if (scratch.hits_.size() < viewpoints.size()) scratch.hits_.resize(viewpoints.size());
    ParallelGains job{
        &map,           &rays, &vc, viewpoints, active, &config, &scratch.visible_, &scratch.worker_visible_,
        &scratch.hits_, tasks};
    runner->run(tasks, &ParallelGains::run, &job);
  }
  for (std::size_t i = 0; i < viewpoints.size(); ++i) {
    scratch.members_.clear();
    if (i < active.size() && active[i] != 0 && !ibox.empty()) {
      if (!parallel) gain_of(map, rays, vc, viewpoints[i], config, scratch.visible_);
      const std::span<const map::VoxelIndex> hits =
          parallel ? std::span<const map::VoxelIndex>(scratch.hits_[i]) : scratch.visible_.indices();
      for (const map::VoxelIndex e : hits) {
        const map::VoxelIndex v = e / per_voxel;  // an element: a voxel, or a voxel's face
        const map::Index3 c = grid.unlinear(v);
        if (!ibox.contains(c)) continue;  // another compartment's surface, seen through an opening
        const auto local =
            static_cast<std::uint32_t>((c.x - ibox.min.x) + d.x * ((c.y - ibox.min.y) + d.y * (c.z - ibox.min.z))) *
                per_voxel +
            e % per_voxel;
        std::int32_t& element = scratch.element_of_local_[local];
        if (element < 0) {
          element = static_cast<std::int32_t>(next_element++);
          scratch.touched_.push_back(local);
          if (element_voxels != nullptr) element_voxels->push_back(v);
        }
        scratch.members_.push_back(static_cast<std::uint32_t>(element));
      }
    }
    out.add_set(scratch.members_);
  }
  out.element_count = next_element;
}

// ---- line 12 --------------------------------------------------------------------------------------------

TourFlightModel order_flight_model(const GviConfig& config) {
  TourFlightModel model;
  model.guidance = config.order_guidance;
  model.yaw_rate_radps = config.yaw_rate_radps;
  model.min_fly_through_mps = kMinFlyThroughSpeedMps;
  return model;
}

Result<VisitOrder> order_vertices(const InspectionGraph& graph, std::span<const Viewpoint> viewpoints,
                                  std::span<const VertexId> selected, std::span<const std::int32_t> node_viewpoints,
                                  const GviConfig& config, std::vector<ShortestPaths>& trees) {
  VisitOrder out;
  out.selected.assign(selected.begin(), selected.end());
  out.node_viewpoints.assign(node_viewpoints.begin(), node_viewpoints.end());
  if (out.node_viewpoints.size() != selected.size()) return Error{"gvi: order_vertices needs one viewpoint per node"};
  for (const std::int32_t vp : out.node_viewpoints) {
    if (vp >= static_cast<std::int32_t>(viewpoints.size())) return Error{"gvi: order_vertices: no such viewpoint"};
  }
  const std::size_t k = selected.size();
  if (k == 0) return Error{"gvi: order_vertices needs at least the robot's vertex"};
  if (trees.size() < k) trees.resize(k);
  for (std::size_t i = 0; i < k; ++i) trees[i].run(graph, selected[i]);
  out.costs_m = tsp::RealCostMatrix(k, 0.0);
  for (std::size_t i = 0; i < k; ++i) {
    for (std::size_t j = i + 1; j < k; ++j) {
      const double d = trees[i].distance_m(selected[j]);  // one value for both directions: exactly symmetric
      if (!std::isfinite(d)) {
        char buf[120];
        std::snprintf(buf, sizeof buf, "gvi: selected vertex %d cannot be reached from vertex %d", selected[j],
                      selected[i]);
        return Error{buf};
      }
      out.costs_m(i, j) = d;
      out.costs_m(j, i) = d;
    }
  }
  if (config.yaw_rate_radps > 0.0) {
    // Flight time: the vehicle turns while it flies, so a leg takes the longer of its distance at cruise speed
    // and its turn at the yaw rate. Symmetric (|Δyaw| is); the robot's node costs no turn (its heading is free).
    out.tsp_costs = tsp::RealCostMatrix(k, 0.0);
    for (std::size_t i = 0; i < k; ++i) {
      for (std::size_t j = i + 1; j < k; ++j) {
        double turn_s = 0.0;
        if (out.node_viewpoints[i] >= 0 && out.node_viewpoints[j] >= 0) {
          const double yaw_i = viewpoints[static_cast<std::size_t>(out.node_viewpoints[i])].yaw_rad;
          const double yaw_j = viewpoints[static_cast<std::size_t>(out.node_viewpoints[j])].yaw_rad;
          turn_s = std::abs(wrap_angle_rad(yaw_j - yaw_i)) / config.yaw_rate_radps;
        }
        const double fly_s = leg_flying_time_s(out.costs_m(i, j), config);
        const double t = std::max(fly_s, turn_s) + config.order_distance_weight * fly_s;
        out.tsp_costs(i, j) = t;
        out.tsp_costs(j, i) = t;
      }
    }
  } else {
    out.tsp_costs = out.costs_m;
  }
  tsp::Budget budget;
  budget.time_ns = config.tsp_time_ns;
  budget.max_iterations = config.tsp_iterations;
  const auto tour = tsp::solve_open_path(out.tsp_costs, 0, budget, config.seed);
  out.order = tour.order;
  out.tsp_cost = tour.cost;
  out.tsp_iterations = tour.iterations;
  if (config.refine_order_passes > 0 && config.yaw_rate_radps > 0.0 && !config.stop_at_viewpoints) {
    // The order by the flight guidance will make of it: corner speeds, braking, the legs' yaw caps.
    std::vector<Eigen::Vector3d> positions(k);
    std::vector<double> yaws(k, std::numeric_limits<double>::quiet_NaN());
    for (std::size_t i = 0; i < k; ++i) {
      positions[i] = graph.position(out.selected[i]);
      if (out.node_viewpoints[i] >= 0) yaws[i] = viewpoints[static_cast<std::size_t>(out.node_viewpoints[i])].yaw_rad;
    }
    const TourFlightModel model = order_flight_model(config);
    const TourNodes nodes{positions, yaws, &out.costs_m};
    const TourRefineStats refined =
        refine_tour(model, nodes, out.order, config.refine_order_passes, config.refine_order_neighbours);
    out.tsp_flight_model_s = refined.before_s;
    out.flight_model_s = refined.after_s;
    out.refine_moves = refined.moves;
    out.tsp_cost = tsp::open_path_cost(out.tsp_costs, out.order);
  }
  out.cost_m = tsp::open_path_cost(out.costs_m, out.order);
  return out;
}

std::vector<std::int32_t> relocate_viewpoints(const CoverSets& sets, std::span<const Viewpoint> viewpoints,
                                              std::span<const std::uint8_t> active, std::span<const std::int32_t> tour,
                                              const Eigen::Vector3d& start, std::int32_t passes,
                                              RelocationStats& stats) {
  stats = {};
  const std::size_t n_sets = std::min({sets.set_count(), viewpoints.size(), active.size()});
  std::vector<std::int32_t> seq;  // the tour's valid entries (a bad index is dropped, never read)
  for (const std::int32_t v : tour) {
    if (v >= 0 && static_cast<std::size_t>(v) < n_sets) seq.push_back(v);
  }
  // Element → the sets that hold it (compressed rows).
  std::vector<std::uint32_t> row(sets.element_count + 1, 0);
  for (std::size_t v = 0; v < n_sets; ++v) {
    for (const std::uint32_t e : sets.set(v)) ++row[e + 1];
  }
  for (std::size_t e = 0; e < sets.element_count; ++e) row[e + 1] += row[e];
  std::vector<std::int32_t> holders(row.back());
  {
    std::vector<std::uint32_t> fill(row.begin(), row.end() - 1);
    for (std::size_t v = 0; v < n_sets; ++v) {
      for (const std::uint32_t e : sets.set(v)) holders[fill[e]++] = static_cast<std::int32_t>(v);
    }
  }
  std::vector<std::uint32_t> count(sets.element_count, 0);  // visits that see each element
  std::vector<std::uint8_t> visited(n_sets, 0);
  for (const std::int32_t v : seq) {
    visited[static_cast<std::size_t>(v)] = 1;
    for (const std::uint32_t e : sets.set(static_cast<std::size_t>(v))) ++count[e];
  }
  const auto position = [&](std::int32_t v) { return viewpoints[static_cast<std::size_t>(v)].position_enu_m; };
  const auto detour = [](const Eigen::Vector3d& prev, const Eigen::Vector3d& c, const Eigen::Vector3d* next) {
    return next ? (c - prev).norm() + (*next - c).norm() - (*next - prev).norm() : (c - prev).norm();
  };
  const auto total_detour = [&](const std::vector<std::int32_t>& q) {
    double sum = 0.0;
    for (std::size_t k = 0; k < q.size(); ++k) {
      const Eigen::Vector3d prev = k == 0 ? start : position(q[k - 1]);
      const Eigen::Vector3d next = k + 1 < q.size() ? position(q[k + 1]) : Eigen::Vector3d::Zero();
      sum += detour(prev, position(q[k]), k + 1 < q.size() ? &next : nullptr);
    }
    return sum;
  };
  stats.detour_before_m = total_detour(seq);
  std::vector<std::uint32_t> mark(sets.element_count, 0);
  std::uint32_t stamp = 0;
  std::vector<std::uint32_t> own;
  for (std::int32_t pass = 0; pass < passes; ++pass) {
    bool changed = false;
    for (std::size_t k = 0; k < seq.size();) {
      const std::int32_t v = seq[k];
      own.clear();
      for (const std::uint32_t e : sets.set(static_cast<std::size_t>(v))) {
        if (count[e] == 1) own.push_back(e);
      }
      if (own.empty()) {  // every element it sees another visit sees too
        for (const std::uint32_t e : sets.set(static_cast<std::size_t>(v))) --count[e];
        visited[static_cast<std::size_t>(v)] = 0;
        seq.erase(seq.begin() + static_cast<std::ptrdiff_t>(k));
        ++stats.dropped;
        changed = true;
        continue;
      }
      const Eigen::Vector3d prev = k == 0 ? start : position(seq[k - 1]);
      const bool has_next = k + 1 < seq.size();
      const Eigen::Vector3d next = has_next ? position(seq[k + 1]) : Eigen::Vector3d::Zero();
      const double current = detour(prev, position(v), has_next ? &next : nullptr);
      // Candidates: the holders of the own element held by the fewest sets; a candidate must hold every own one.
      std::uint32_t rarest = own.front();
      for (const std::uint32_t e : own) {
        if (row[e + 1] - row[e] < row[rarest + 1] - row[rarest]) rarest = e;
      }
      ++stamp;
      for (const std::uint32_t e : own) mark[e] = stamp;
      std::int32_t best = -1;
      double best_detour = current - 1e-6;
      for (std::uint32_t h = row[rarest]; h < row[rarest + 1]; ++h) {
        const std::int32_t c = holders[h];
        if (c == v || visited[static_cast<std::size_t>(c)] != 0 || active[static_cast<std::size_t>(c)] == 0) continue;
        const double d = detour(prev, position(c), has_next ? &next : nullptr);
        if (!(d < best_detour)) continue;
        std::size_t held = 0;
        for (const std::uint32_t e : sets.set(static_cast<std::size_t>(c))) held += mark[e] == stamp ? 1U : 0U;
        if (held != own.size()) continue;
        best = c;
        best_detour = d;
      }
      if (best >= 0) {
        for (const std::uint32_t e : sets.set(static_cast<std::size_t>(v))) --count[e];
        for (const std::uint32_t e : sets.set(static_cast<std::size_t>(best))) ++count[e];
        visited[static_cast<std::size_t>(v)] = 0;
        visited[static_cast<std::size_t>(best)] = 1;
        seq[k] = best;
        ++stats.swapped;
        changed = true;
      }
      ++k;
    }
    if (!changed) break;
  }
  stats.detour_after_m = total_detour(seq);
  return seq;
}

double leg_flying_time_s(double distance_m, const GviConfig& config) {
  const double v = config.nominal_speed_mps;
  const double a = config.order_accel_mps2;
  if (!(a > 0.0)) return distance_m / v;
  // Rest to rest: a triangle below 2 · v²/(2a) = v²/a, else a trapezoid with v/a of accelerating and braking.
  if (distance_m < v * v / a) return 2.0 * std::sqrt(distance_m / a);
  return distance_m / v + v / a;
}

// ---- line 13 --------------------------------------------------------------------------------------------

Path compute_gvi_path(const map::VoxelMap& map, const InspectionGraph& graph, std::span<const Viewpoint> viewpoints,
                      const VisitOrder& order, std::span<const ShortestPaths> trees, const GviConfig& config,
                      std::vector<std::size_t>* visit_waypoints) {
  Path path;
  if (visit_waypoints != nullptr) visit_waypoints->clear();
  if (order.order.empty()) return path;
  const VertexId start = order.selected[static_cast<std::size_t>(order.order[0])];
  Waypoint first;
  first.position_enu_m = graph.position(start);
  path.push_back(first);
  std::vector<VertexId> leg;
  std::vector<Eigen::Vector3d> points;
  for (std::size_t t = 0; t + 1 < order.order.size(); ++t) {
    const auto from = static_cast<std::size_t>(order.order[t]);
    const auto to_node = static_cast<std::size_t>(order.order[t + 1]);
    const VertexId to = order.selected[to_node];
    leg.clear();
    trees[from].append_path(to, leg);  // reachable: order_vertices checked every pair
    points.clear();
    for (const VertexId v : leg) points.push_back(graph.position(v));
    if (config.shortcut && points.size() > 2) {
      // String pulling inside the leg: from each kept point, jump to the farthest later point of the leg whose
      // swept robot box is free — the same test every graph edge passed, so clearance is kept. The leg's ends
      // (the viewpoints) always stay.
      std::size_t kept = 1;  // points[0] stays
      std::size_t i = 0;
      const std::size_t last = points.size() - 1;
      while (i < last) {
        std::size_t j = last;
        while (j > i + 1 && !is_free(map::segment_collision(map, points[i], points[j], config.robot))) --j;
        points[kept++] = points[j];
        i = j;
      }
      points.resize(kept);
    }
    const Viewpoint& vp = viewpoints[static_cast<std::size_t>(order.node_viewpoints[to_node])];
    // The leg's speed cap: the turn from the previous viewpoint's yaw must be done on arrival.
    // The first viewpoint is a stop (the robot's heading at the start is not the plan's), and so is one whose
    // turn a leg this short cannot hold at a useful speed: turning in place is then quicker than crawling.
    const std::int32_t from_vp = order.node_viewpoints[from];
    bool must_stop = config.stop_at_viewpoints || t + 2 == order.order.size() || from_vp < 0;
    double max_speed_mps = 0.0;
    if (!must_stop && config.yaw_rate_radps > 0.0) {
      double leg_m = 0.0;
      for (std::size_t p = 1; p < points.size(); ++p) leg_m += (points[p] - points[p - 1]).norm();
      const double turn_rad =
          std::abs(wrap_angle_rad(vp.yaw_rad - viewpoints[static_cast<std::size_t>(from_vp)].yaw_rad));
      const double v = turn_rad > 1e-9 ? leg_m * config.yaw_rate_radps / turn_rad : config.nominal_speed_mps;
      if (v < kMinFlyThroughSpeedMps) {
        must_stop = true;
      } else if (v < config.nominal_speed_mps) {
        max_speed_mps = v;
      }
    } else if (!must_stop) {
      // No yaw rate to plan with: fly through only where the heading does not change.
      must_stop = std::abs(wrap_angle_rad(vp.yaw_rad - viewpoints[static_cast<std::size_t>(from_vp)].yaw_rad)) > 1e-9;
    }
    for (std::size_t p = 1; p + 1 < points.size(); ++p) {
      Waypoint w;
      w.position_enu_m = points[p];
      w.yaw_rad = vp.yaw_rad;  // turn towards the next viewpoint's heading along the whole leg
      w.yaw_mode = YawMode::kFixed;
      w.max_speed_mps = max_speed_mps;
      path.push_back(w);
    }
    Waypoint stop;
    stop.position_enu_m = points.back();
    stop.yaw_rad = vp.yaw_rad;
    stop.yaw_mode = YawMode::kFixed;
    stop.max_speed_mps = max_speed_mps;
    stop.stop = must_stop;
    stop.dwell_s = stop.stop ? config.viewpoint_dwell_s : 0.0;
    if (visit_waypoints != nullptr) visit_waypoints->push_back(path.size());
    path.push_back(stop);
  }
  return path;
}

Path round_gvi_corners(const map::VoxelMap& map, const map::RobotBox& robot, std::span<const Waypoint> path,
                       double corner_cut_m, std::int32_t passes, double overshoot_m,
                       std::vector<std::size_t>* visit_waypoints) {
  Path current(path.begin(), path.end());
  if (!(corner_cut_m > 0.0) || passes <= 0 || current.size() < 3) return current;
  const double min_cos_turn = std::cos(5.0 * std::numbers::pi / 180.0);
  const double max_cos_reversal = std::cos(10.0 * std::numbers::pi / 180.0);  // cos of 180° − 170°
  std::vector<std::size_t> new_index;  // per waypoint of `current`, its first waypoint in `next`
  Path next;
  for (std::int32_t pass = 0; pass < passes; ++pass) {
    next.clear();
    new_index.assign(current.size(), 0);
    next.push_back(current.front());
    for (std::size_t i = 1; i + 1 < current.size(); ++i) {
      const Waypoint& w = current[i];
      new_index[i] = next.size();
      const Eigen::Vector3d& a = current[i - 1].position_enu_m;
      const Eigen::Vector3d& b = w.position_enu_m;
      const Eigen::Vector3d& c = current[i + 1].position_enu_m;
      const double in_m = (b - a).norm();
      const double out_m = (c - b).norm();
      // A turn of more than 5° and less than 170°: a reversal has no bisector, and its cut points would coincide.
      const double dot = (b - a).dot(c - b);
      bool cut = !w.stop && in_m > 1e-6 && out_m > 1e-6 && dot < min_cos_turn * in_m * out_m &&
                 dot > -max_cos_reversal * in_m * out_m;
      // A corner flown at speed is overshot: the vehicle runs on along its incoming direction before it turns
      // (exp2, cut without this check: 0.17 m past a rounded 90° corner, into a wall stiffener). Round only
      // where the box is free that far beyond the corner, straight on and along the bisector of the turn.
      if (cut && overshoot_m > 0.0) {
        const Eigen::Vector3d ahead = (b - a) / in_m;
        const Eigen::Vector3d bisector = (ahead + (c - b) / out_m).normalized();
        cut = map::segment_collision(map, b, b + overshoot_m * ahead, robot) == map::CollisionStatus::kFree &&
              map::segment_collision(map, b, b + overshoot_m * bisector, robot) == map::CollisionStatus::kFree;
      }
      const double d = std::min({corner_cut_m, 0.25 * in_m, 0.25 * out_m});
      const Eigen::Vector3d q = cut ? Eigen::Vector3d(b + (d / in_m) * (a - b)) : b;
      const Eigen::Vector3d r = cut ? Eigen::Vector3d(b + (d / out_m) * (c - b)) : b;
      if (cut) cut = map::segment_collision(map, q, r, robot) == map::CollisionStatus::kFree;
      if (!cut) {
        next.push_back(w);
        continue;
      }
      Waypoint first = w;
      first.position_enu_m = q;
      Waypoint second = w;
      second.position_enu_m = r;
      next.push_back(first);
      next.push_back(second);
    }
    new_index.back() = next.size();
    next.push_back(current.back());
    if (visit_waypoints != nullptr) {
      for (std::size_t& v : *visit_waypoints) v = new_index[v];
    }
    current.swap(next);
  }
  return current;
}

namespace {

/// The robot box swept along the arc guidance flies at corner i of `path` with `tolerance_m` is free (sampled every
/// ≤ 0.05 m); a corner guidance flies sharp is trivially so.
bool arc_free(const map::VoxelMap& map, const map::RobotBox& robot, const GuidanceConfig& guidance,
              std::span<const Waypoint> path, std::size_t i, double tolerance_m) {
  const Eigen::Vector3d& before = path[i - 1].position_enu_m;
  const Eigen::Vector3d& at = path[i].position_enu_m;
  const Eigen::Vector3d& after = path[i + 1].position_enu_m;
  const double b = corner_blend_half_width(before, at, after, guidance.corner_blend_m, tolerance_m);
  if (!(b > 0.0)) return true;
  const CornerArc arc = corner_arc(before, at, after, b);
  const auto pieces =
      std::max<std::int32_t>(2, static_cast<std::int32_t>(std::ceil(arc.radius_m * arc.turn_rad / 0.05)));
  Eigen::Vector3d from = arc.point(0.0);
  for (std::int32_t k = 1; k <= pieces; ++k) {
    const Eigen::Vector3d to = arc.point(static_cast<double>(k) / pieces);
    if (!is_free(map::segment_collision(map, from, to, robot))) return false;
    from = to;
  }
  return true;
}

/// How far inside corner i its arc with `tolerance_m` passes (0: flown sharp), and the corner's outward bisector.
double arc_depth_m(std::span<const Waypoint> path, std::size_t i, const GuidanceConfig& guidance, double tolerance_m,
                   Eigen::Vector3d& outward) {
  const Eigen::Vector3d& at = path[i].position_enu_m;
  const double b = corner_blend_half_width(path[i - 1].position_enu_m, at, path[i + 1].position_enu_m,
                                           guidance.corner_blend_m, tolerance_m);
  if (!(b > 0.0)) return 0.0;
  const CornerArc arc = corner_arc(path[i - 1].position_enu_m, at, path[i + 1].position_enu_m, b);
  const Eigen::Vector3d middle = arc.point(0.5);
  const double depth = (at - middle).norm();
  if (depth > 1e-9) outward = (at - middle) / depth;
  return depth;
}

}  // namespace

std::size_t widen_corner_arcs(const map::VoxelMap& map, const map::RobotBox& robot, const GuidanceConfig& guidance,
                              double tolerance_m, Path& path, std::span<const std::size_t> visits, VisitArcs visit_arcs,
                              const std::function<bool(std::size_t, const Eigen::Vector3d&)>& accept_visit) {
  if (!(tolerance_m > guidance.corner_blend_tolerance_m) || !(guidance.corner_blend_m > 0.0)) return 0;
  const auto interior = [&](std::size_t i) { return i >= 1 && i + 1 < path.size() && !path[i].stop; };
  if (visit_arcs == VisitArcs::kChecked && !accept_visit) visit_arcs = VisitArcs::kKeep;
  // Per waypoint: what its corner may get.
  enum Role : std::uint8_t { kAny, kOwn, kAsk, kMoved };
  std::vector<std::uint8_t> role(path.size(), kAny);
  std::vector<Eigen::Vector3d> original(visit_arcs == VisitArcs::kThrough ? path.size() : 0);
  for (const std::size_t i : visits) {
    if (i >= path.size() || visit_arcs == VisitArcs::kWiden) continue;
    role[i] = visit_arcs == VisitArcs::kChecked ? kAsk : kOwn;  // kThrough: kOwn unless moved below
  }
  const auto own_half_width = [&](std::size_t i) {
    return corner_blend_half_width(path[i - 1].position_enu_m, path[i].position_enu_m, path[i + 1].position_enu_m,
                                   guidance.corner_blend_m, guidance.corner_blend_tolerance_m);
  };
  const auto half_width = [&](std::size_t i, double tol) {
    return corner_blend_half_width(path[i - 1].position_enu_m, path[i].position_enu_m, path[i + 1].position_enu_m,
                                   guidance.corner_blend_m, tol);
  };
  // kThrough: the viewpoint's corner moved out along its bisector by the wider arc's depth, so that the arc's
  // middle — where the reference is when it reaches the viewpoint — is the viewpoint again; only where the moved
  // corner's box, both legs to it and the arc are free, and never next to another moved corner (so every leg has
  // at most one moved end, checked against the other as it stays).
  for (const std::size_t i : visit_arcs == VisitArcs::kThrough ? visits : std::span<const std::size_t>()) {
    if (!interior(i) || role[i - 1] == kMoved || role[i + 1] == kMoved) continue;
    const Eigen::Vector3d viewpoint = path[i].position_enu_m;
    for (const double tol : {tolerance_m, 0.5 * tolerance_m}) {
      if (!(tol > guidance.corner_blend_tolerance_m)) break;
      // Moving the corner sharpens its turn, which deepens the arc: a few fixed-point steps (corner = viewpoint +
      // the depth of the arc at the corner) bring the arc's middle onto the viewpoint.
      Eigen::Vector3d outward = Eigen::Vector3d::Zero();
      double depth = 0.0;
      for (int step = 0; step < 4; ++step) {
        depth = arc_depth_m(path, i, guidance, tol, outward);
        if (!(depth > 1e-3)) break;
        path[i].position_enu_m = viewpoint + depth * outward;
      }
      const bool ok = depth > 1e-3 && is_free(map::box_collision(map, path[i].position_enu_m, robot)) &&
                      is_free(map::segment_collision(map, path[i - 1].position_enu_m, path[i].position_enu_m, robot)) &&
                      is_free(map::segment_collision(map, path[i].position_enu_m, path[i + 1].position_enu_m, robot)) &&
                      half_width(i, tol) > own_half_width(i) + 1e-9 && arc_free(map, robot, guidance, path, i, tol);
      if (ok) {
        original[i] = viewpoint;
        role[i] = kMoved;
        path[i].blend_tolerance_m = tol;
        break;
      }
      path[i].position_enu_m = viewpoint;
      if (!(depth > 1e-3)) break;
    }
  }
  // Every other corner: the widest arc (the full tolerance, else half) whose sweep is free and wider than the
  // guidance's own; a viewpoint's under kChecked only if accept_visit agrees.
  for (std::size_t i = 1; i + 1 < path.size(); ++i) {
    if (!interior(i) || role[i] == kOwn || role[i] == kMoved) continue;
    path[i].blend_tolerance_m = 0.0;
    const double own_b = own_half_width(i);
    for (const double tol : {tolerance_m, 0.5 * tolerance_m}) {
      if (!(tol > guidance.corner_blend_tolerance_m)) break;
      const double b = half_width(i, tol);
      if (!(b > own_b + 1e-9)) break;  // held by half a segment (or the blend's own size): nothing to gain
      if (!arc_free(map, robot, guidance, path, i, tol)) continue;
      if (role[i] == kAsk) {
        const CornerArc arc =
            corner_arc(path[i - 1].position_enu_m, path[i].position_enu_m, path[i + 1].position_enu_m, b);
        if (!accept_visit(i, arc.point(0.5))) continue;
      }
      path[i].blend_tolerance_m = tol;
      break;
    }
  }
  // A moved corner turns its neighbours' segments: every widened arc is checked again on the final path; one that
  // is no longer free goes back to guidance's own (a moved corner back to the viewpoint, whose legs were free
  // before; that may turn its neighbours again, hence until nothing changes).
  for (bool changed = true; changed;) {
    changed = false;
    for (std::size_t i = 1; i + 1 < path.size(); ++i) {
      const double tol = path[i].blend_tolerance_m;
      if (!(tol > 0.0) || arc_free(map, robot, guidance, path, i, tol)) continue;
      path[i].blend_tolerance_m = 0.0;
      if (role[i] == kMoved) {
        path[i].position_enu_m = original[i];
        role[i] = kOwn;
      }
      changed = true;
    }
  }
  std::size_t widened = 0;
  for (const Waypoint& w : path) widened += w.blend_tolerance_m > 0.0 ? 1U : 0U;
  return widened;
}

const char* to_string(GviStage stage) {
  switch (stage) {
    case GviStage::kEsdf:
      return "esdf";
    case GviStage::kViewpoints:
      return "viewpoints";
    case GviStage::kGraph:
      return "graph";
    case GviStage::kExtend:
      return "extend";
    case GviStage::kGains:
      return "gains";
    case GviStage::kCover:
      return "cover";
    case GviStage::kOrder:
      return "order";
    case GviStage::kPath:
      return "path";
    case GviStage::kCount:
      break;
  }
  return "?";
}

// ---- the planner ----------------------------------------------------------------------------------------

Result<GviPlanner> GviPlanner::create(const map::GridGeometry& grid, const Eigen::Vector3d& max_prior_size_m,
                                      std::size_t camera_rays, const GviConfig& config) {
  if (Status s = validate(config); !s.ok()) return s.error();
  if (!max_prior_size_m.allFinite() || (max_prior_size_m.array() <= 0.0).any()) {
    return Error{"gvi: the largest compartment prior must have a positive finite size"};
  }
  if (camera_rays == 0) return Error{"gvi: the camera model has no rays"};
  const Eigen::Vector3d box_size = max_prior_size_m + Eigen::Vector3d::Constant(2.0 * config.box_margin_m);
  const Eigen::Vector3d esdf_size = box_size + Eigen::Vector3d::Constant(2.0 * config.delta_max_m);
  GviPlanner planner;
  planner.config_ = config;
  planner.grid_ = grid;
  planner.max_prior_size_m_ = max_prior_size_m;
  auto esdf = map::Esdf::create(grid, box_voxel_capacity(esdf_size, grid.resolution_m()));
  if (!esdf.ok()) return Error{"gvi: " + esdf.error().message};
  planner.esdf_ = std::move(esdf).value();
  const std::size_t per_voxel = config.gains_by_face ? map::VoxelMap::kFaces : 1;
  planner.gain_scratch_ = GainScratch(grid.voxel_count() * per_voxel, camera_rays,
                                      box_voxel_capacity(box_size, grid.resolution_m()) * per_voxel);
  planner.reference_.emplace(config.order_guidance);
  return planner;
}

std::vector<std::size_t> GviPlanner::prune_by_path(const map::VoxelMap& map, const map::CameraRays& rays,
                                                   const map::SurfaceFilter& vc, const map::Aabb& prior,
                                                   const VisitOrder& order, std::span<const std::int32_t> greedy_order,
                                                   GviStats& stats) {
  const std::size_t m = order.order.size();
  std::vector<std::size_t> visit(m);  // position in the tour → node
  for (std::size_t p = 0; p < m; ++p) visit[p] = static_cast<std::size_t>(order.order[p]);
  std::vector<std::size_t> keep;
  // The path as it would be flown, to sample the legs on.
  std::vector<std::size_t> visit_waypoints;
  const Path path = compute_gvi_path(map, graph_, viewpoints_, order, trees_, config_, &visit_waypoints);
  if (visit_waypoints.size() + 1 != m) {
    keep.assign(visit.begin(), visit.end());
    return keep;
  }
  // Element lookup: the gains' box-local index → element id, as compute_visual_gains left it.
  const map::GridGeometry& grid = map.grid();
  const map::IndexBox ibox = grid.index_box_of(gain_box(prior, config_));
  const map::Index3 d = ibox.dims();
  const std::uint32_t per_voxel = config_.gains_by_face ? map::VoxelMap::kFaces : 1U;
  const auto element_of = [&](map::VoxelIndex e) -> std::int32_t {
    const map::Index3 c = grid.unlinear(e / per_voxel);
    if (!ibox.contains(c)) return -1;
    const auto local =
        static_cast<std::uint32_t>((c.x - ibox.min.x) + d.x * ((c.y - ibox.min.y) + d.y * (c.z - ibox.min.z))) *
            per_voxel +
        e % per_voxel;
    return gain_scratch_.element_of_local_[local];
  };
  // Each leg's elements (leg p arrives at tour position p; the first, from the robot's unknown heading, is not
  // sampled), the heading turning evenly from the previous viewpoint's to the next one's.
  const std::size_t elements = gains_.element_count;
  std::vector<std::vector<std::uint32_t>> leg_elements(m);
  std::vector<std::uint32_t> mark(elements, 0);
  std::vector<std::uint32_t> hits(elements, 0);
  std::uint32_t stamp = 0;
  const auto min_hits = static_cast<std::uint32_t>(config_.path_sample_min_hits);
  for (std::size_t p = 2; p < m; ++p) {
    const std::size_t from_w = visit_waypoints[p - 2];
    const std::size_t to_w = visit_waypoints[p - 1];
    double leg_m = 0.0;
    for (std::size_t w = from_w + 1; w <= to_w; ++w)
      leg_m += (path[w].position_enu_m - path[w - 1].position_enu_m).norm();
    if (leg_m < 1.5 * config_.path_sample_spacing_m) continue;
    const double yaw_from = viewpoints_[static_cast<std::size_t>(order.node_viewpoints[visit[p - 1]])].yaw_rad;
    const double yaw_to = viewpoints_[static_cast<std::size_t>(order.node_viewpoints[visit[p]])].yaw_rad;
    ++stamp;
    std::vector<std::uint32_t>& out = leg_elements[p];
    double along = 0.0;  // arc length at the start of segment w
    double next_s = config_.path_sample_spacing_m;
    for (std::size_t w = from_w + 1; w <= to_w; ++w) {
      const Eigen::Vector3d a = path[w - 1].position_enu_m;
      const Eigen::Vector3d b = path[w].position_enu_m;
      const double seg = (b - a).norm();
      while (next_s < along + seg && next_s < leg_m - 0.5 * config_.path_sample_spacing_m) {
        Viewpoint sample;
        sample.position_enu_m = a + (b - a) * ((next_s - along) / seg);
        sample.yaw_rad = wrap_angle_rad(yaw_from + wrap_angle_rad(yaw_to - yaw_from) * (next_s / leg_m));
        gain_of(map, rays, vc, sample, config_, gain_scratch_.visible_);
        ++stats.path_samples;
        for (const map::VoxelIndex e : gain_scratch_.visible_.indices()) {
          const std::int32_t element = element_of(e);
          if (element < 0) continue;
          const auto el = static_cast<std::size_t>(element);
          if (mark[el] != stamp) {
            mark[el] = stamp;
            hits[el] = 0;
          }
          if (++hits[el] == min_hits) out.push_back(static_cast<std::uint32_t>(element));
        }
        next_s += config_.path_sample_spacing_m;
      }
      along += seg;
    }
    std::sort(out.begin(), out.end());
  }
  // How many viewpoints and legs see each element.
  std::vector<std::uint32_t> seen_by(elements, 0);
  std::vector<std::size_t> position_of_viewpoint(viewpoints_.size(), 0);
  for (std::size_t p = 1; p < m; ++p) {
    const auto vp = static_cast<std::size_t>(order.node_viewpoints[visit[p]]);
    position_of_viewpoint[vp] = p;
    for (const std::uint32_t e : gains_.set(vp)) ++seen_by[e];
    for (const std::uint32_t e : leg_elements[p]) ++seen_by[e];
  }
  // The tour as a linked list; arriving_leg[p] = the leg arriving at position p (m = the empty leg).
  std::vector<std::size_t> prev(m);
  std::vector<std::size_t> next(m);
  std::vector<std::size_t> arriving_leg(m + 1);
  for (std::size_t p = 0; p < m; ++p) {
    prev[p] = p == 0 ? 0 : p - 1;
    next[p] = p + 1;  // m = none
    arriving_leg[p] = p;
  }
  leg_elements.emplace_back();  // index m: the empty leg
  const auto has = [&](std::size_t leg, std::uint32_t e) {
    const std::vector<std::uint32_t>& v = leg_elements[leg];
    return std::binary_search(v.begin(), v.end(), e);
  };
  std::vector<std::uint8_t> dropped(m, 0);
  std::size_t left = m - 1;
  for (auto it = greedy_order.rbegin(); it != greedy_order.rend() && left > 1; ++it) {
    const std::size_t p = position_of_viewpoint[static_cast<std::size_t>(*it)];
    if (p == 0) continue;
    const std::size_t in_leg = arriving_leg[p];
    const std::size_t out_leg = next[p] < m ? arriving_leg[next[p]] : m;
    std::uint32_t own = 0;
    for (const std::uint32_t e : gains_.set(static_cast<std::size_t>(*it))) {
      const std::uint32_t others = seen_by[e] - 1U - (has(in_leg, e) ? 1U : 0U) - (has(out_leg, e) ? 1U : 0U);
      if (others == 0) ++own;
    }
    if (own >= std::max<std::uint32_t>(1, config_.min_gain_voxels)) continue;
    for (const std::uint32_t e : gains_.set(static_cast<std::size_t>(*it))) --seen_by[e];
    for (const std::uint32_t e : leg_elements[in_leg]) --seen_by[e];
    if (out_leg != m) {
      for (const std::uint32_t e : leg_elements[out_leg]) --seen_by[e];
    }
    dropped[p] = 1;
    --left;
    ++stats.pruned_by_path;
    if (next[p] < m) {
      arriving_leg[next[p]] = m;  // the leg that now joins the neighbours: counted as seeing nothing
      prev[next[p]] = prev[p];
    }
    next[prev[p]] = next[p];
  }
  for (std::size_t p = 0; p < m; ++p) {
    if (dropped[p] == 0) keep.push_back(visit[p]);
  }
  return keep;
}

Result<GviPlan> GviPlanner::plan(const map::VoxelMap& map, const map::CameraRays& rays, const map::SurfaceFilter& vc,
                                 const map::Aabb& prior, const Eigen::Vector3d& robot_position_enu_m) {
  if (!(map.grid() == grid_)) return Error{"gvi: the map's lattice differs from the one the planner was made for"};
  if (!robot_position_enu_m.allFinite()) return Error{"gvi: the robot position is not finite"};
  if (!prior.valid()) return Error{"gvi: the compartment prior box is invalid"};
  if ((prior.size_m().array() > max_prior_size_m_.array() + 1e-9).any()) {
    return Error{"gvi: the compartment prior is larger than the planner was sized for (GviPlanner::create)"};
  }
  const map::Aabb box = inspection_box(prior, config_);
  if (!box.valid()) return Error{"gvi: the inspection box is empty (the height cap is below the compartment)"};
  GviPlan plan;
  GviStats& stats = plan.stats;
  TimeNs t_ns = now_ns_ ? now_ns_() : 0;
  const auto lap = [&](GviStage stage) {
    if (!now_ns_) return;
    const TimeNs now = now_ns_();
    stats.stage_ns[static_cast<std::size_t>(stage)] = now - t_ns;
    t_ns = now;
  };
  if (Status s = esdf_.compute(map, esdf_region(box, config_)); !s.ok()) return Error{"gvi: " + s.error().message};
  lap(GviStage::kEsdf);
  stats.viewpoint = generate_viewpoints(map, esdf_, box, config_, viewpoints_);
  stats.viewpoints = static_cast<std::uint32_t>(viewpoints_.size());
  lap(GviStage::kViewpoints);
  const VertexId robot = build_graph(map, viewpoints_, robot_position_enu_m, config_, graph_);
  lap(GviStage::kGraph);
  stats.extension = extend_graph(map, box, config_, robot, graph_, reachable_);
  lap(GviStage::kExtend);
  stats.graph_vertices = static_cast<std::uint32_t>(graph_.vertex_count());
  stats.graph_edges = static_cast<std::uint32_t>(graph_.edge_count());
  if (!viewpoints_.empty() && graph_.edges(robot).empty()) {
    return Error{"gvi: the robot's position cannot be joined to the graph (its box is not free, or no free edge)"};
  }

  compute_visual_gains(map, rays, vc, gain_box(prior, config_), viewpoints_, reachable_, config_, gain_scratch_, gains_,
                       &element_voxels_, runner_);
  lap(GviStage::kGains);
  const CoverResult cover = greedy_cover(gains_, config_.min_gain_voxels);
  lap(GviStage::kCover);
  stats.coverable_voxels = cover.coverable;
  stats.covered_voxels = cover.covered;
  stats.selected = static_cast<std::uint32_t>(cover.selected.size());
  stats.gain_evaluations = cover.evaluations;
  if (cover.selected.empty()) return plan;  // nothing left to see from here: an empty path

  std::vector<VertexId> selected;
  std::vector<std::int32_t> node_viewpoints;
  selected.reserve(cover.selected.size() + 1);
  node_viewpoints.reserve(cover.selected.size() + 1);
  selected.push_back(robot);  // line 11
  node_viewpoints.push_back(-1);
  for (const std::int32_t vp : cover.selected) {
    selected.push_back(graph_.vertex_of_viewpoint(vp));
    node_viewpoints.push_back(vp);
  }
  auto order = order_vertices(graph_, viewpoints_, selected, node_viewpoints, config_, trees_);
  if (!order.ok()) return order.error();
  if (config_.prune_seen_from_path && order->order.size() > 2) {
    const std::vector<std::size_t> keep = prune_by_path(map, rays, vc, prior, order.value(), cover.selected, stats);
    if (keep.size() + 1 < order->selected.size()) {
      std::vector<VertexId> kept_vertices;
      std::vector<std::int32_t> kept_viewpoints;
      for (const std::size_t node : keep) {
        kept_vertices.push_back(order->selected[node]);
        kept_viewpoints.push_back(order->node_viewpoints[node]);
      }
      order = order_vertices(graph_, viewpoints_, kept_vertices, kept_viewpoints, config_, trees_);
      if (!order.ok()) return order.error();
      stats.selected = static_cast<std::uint32_t>(kept_vertices.size() - 1);
    }
  }
  if (config_.relocate_passes > 0 && order->order.size() > 2) {
    std::vector<std::int32_t> tour;
    for (std::size_t t = 1; t < order->order.size(); ++t) {
      tour.push_back(order->node_viewpoints[static_cast<std::size_t>(order->order[t])]);
    }
    const std::vector<std::int32_t> moved = relocate_viewpoints(
        gains_, viewpoints_, reachable_, tour, robot_position_enu_m, config_.relocate_passes, stats.relocation);
    if (stats.relocation.swapped + stats.relocation.dropped > 0 && !moved.empty()) {
      std::vector<VertexId> moved_vertices{robot};
      std::vector<std::int32_t> moved_viewpoints{-1};
      for (const std::int32_t vp : moved) {
        moved_vertices.push_back(graph_.vertex_of_viewpoint(vp));
        moved_viewpoints.push_back(vp);
      }
      order = order_vertices(graph_, viewpoints_, moved_vertices, moved_viewpoints, config_, trees_);
      if (!order.ok()) return order.error();
      stats.selected = static_cast<std::uint32_t>(moved.size());
    }
  }
  plan.order = std::move(order).value();
  lap(GviStage::kOrder);
  plan.path = compute_gvi_path(map, graph_, viewpoints_, plan.order, trees_, config_, &plan.visit_waypoints);
  if (config_.corner_cut_m > 0.0) {
    plan.path = round_gvi_corners(map, config_.robot, plan.path, config_.corner_cut_m, config_.corner_passes,
                                  config_.corner_overshoot_m, &plan.visit_waypoints);
  }
  if (config_.corner_arc_tolerance_m > 0.0) {
    VisitArcs visit_arcs = config_.corner_arc_visits;
    if (visit_arcs == VisitArcs::kChecked && config_.gains_by_face) visit_arcs = VisitArcs::kKeep;  // voxels only
    // kChecked: what each visit alone sees (its own share of the cover), and whether a camera at the arc's middle
    // with the viewpoint's heading still sees enough of it.
    std::vector<std::uint32_t> seen_by(visit_arcs == VisitArcs::kChecked ? gains_.element_count : 0, 0);
    std::vector<std::int32_t> visit_of_waypoint(visit_arcs == VisitArcs::kChecked ? plan.path.size() : 0, -1);
    if (visit_arcs == VisitArcs::kChecked) {
      for (std::size_t t = 1; t < plan.order.order.size(); ++t) {
        const std::int32_t vp = plan.order.node_viewpoints[static_cast<std::size_t>(plan.order.order[t])];
        for (const std::uint32_t e : gains_.set(static_cast<std::size_t>(vp))) ++seen_by[e];
        if (t - 1 < plan.visit_waypoints.size() && plan.visit_waypoints[t - 1] < visit_of_waypoint.size()) {
          visit_of_waypoint[plan.visit_waypoints[t - 1]] = vp;
        }
      }
    }
    const auto accept = [&](std::size_t waypoint, const Eigen::Vector3d& middle) {
      const std::int32_t vp = waypoint < visit_of_waypoint.size() ? visit_of_waypoint[waypoint] : -1;
      if (vp < 0) return false;
      Viewpoint there = viewpoints_[static_cast<std::size_t>(vp)];
      there.position_enu_m = middle;
      gain_of(map, rays, vc, there, config_, gain_scratch_.visible_);
      std::size_t own = 0;
      std::size_t kept = 0;
      for (const std::uint32_t e : gains_.set(static_cast<std::size_t>(vp))) {
        if (seen_by[e] != 1) continue;
        ++own;
        kept += gain_scratch_.visible_.contains(element_voxels_[e]) ? 1U : 0U;
      }
      if (static_cast<double>(kept) < config_.corner_arc_visit_share * static_cast<double>(own)) return false;
      // Accepted: what the camera no longer sees from here is left to the other visits that see it (their own now).
      for (const std::uint32_t e : gains_.set(static_cast<std::size_t>(vp))) {
        if (seen_by[e] > 1 && !gain_scratch_.visible_.contains(element_voxels_[e])) --seen_by[e];
      }
      return true;
    };
    stats.arcs_widened = static_cast<std::uint32_t>(widen_corner_arcs(map, config_.robot, config_.order_guidance,
                                                                      config_.corner_arc_tolerance_m, plan.path,
                                                                      plan.visit_waypoints, visit_arcs, accept));
  }
  lap(GviStage::kPath);
  for (std::size_t t = 1; t < plan.order.order.size(); ++t) {
    plan.visit_viewpoints.push_back(plan.order.node_viewpoints[static_cast<std::size_t>(plan.order.order[t])]);
  }
  stats.path_m = path_length_m(plan.path);
  if (!plan.path.empty()) {
    // Guidance's 50 Hz tick; a flight longer than the limit is not one a battery carries.
    constexpr TimeNs kTickNs = kNsPerS / 50;
    constexpr TimeNs kLimitNs = 3600 * kNsPerS;
    stats.reference_flight_s = reference_->reference_time_s(plan.path, kTickNs, kLimitNs);
  }
  return plan;
}

}  // namespace ballast::mission

#pragma once
// Manhole detection from one LiDAR scan (issue 8; DESIGN §1 "Transit"; docs/manholes.md).
//
// The blueprint gives no manhole positions, only the approximate box of each compartment. Given the
// box of the compartment the robot is in and of the next one, the detector looks at the wall between
// them and reports the openings in it that look like manholes:
//   1. wall plane: RANSAC (seeded, deterministic) on the returns within a slab around the expected wall,
//      normal constrained near the expected axis, refined by least squares;
//   2. every pixel is classified against that plane from its ray: the return lies on the plane (wall),
//      in front of it (occluder: stiffener, bracket, pipe), or the ray went through the plane (a return
//      beyond it, or no return at all — both mean "open");
//   3. connected components of "through" pixels in the destaggered range image are the candidate
//      openings; a candidate must be closed (wall all round, within the searched part of the wall);
//   4. its edges are located between the last wall pixel and the first open pixel of each image row
//      (left/right) and column (top/bottom) in the central band of the opening, intersecting the
//      intervals that the pixels allow; the rectangle must fall in the size window;
//   5. empty-box check: no return within the robot's passage volume (from front_check_depth_m in front
//      of the wall to empty_depth_m behind it) projects into the opening — a blocked manhole is dropped.
// Confirmation over several scans is ManholeTracker's job (manhole_tracker.hpp).
//
// After construction detect() does not allocate: every scratch buffer is sized for the ray table.
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "core/geometry.hpp"
#include "core/lidar_scan.hpp"
#include "core/result.hpp"
#include "mission/manhole/lidar_rays.hpp"

namespace ballast::mission {

/// A compartment as the blueprint prior gives it: an axis-aligned box in the world (ENU).
struct CompartmentPrior {
  Eigen::Vector3d centre_enu = Eigen::Vector3d::Zero();  ///< metres
  Eigen::Vector3d size_m = Eigen::Vector3d::Zero();      ///< extent along x, y, z; metres, > 0
};

/// Where to look: the wall between the compartment the robot is in and the next one. The wall is taken
/// perpendicular to the world axis (x or y) along which the two centres differ most, midway between the
/// two boxes' facing sides; it spans the boxes' overlap sideways and their union vertically.
struct WallHint {
  CompartmentPrior current;
  CompartmentPrior next;
};

/// Detector parameters. Defaults suit an OS0-64 in a ballast tank with blueprint priors off by up to
/// 0.3 m in position and 10 % in size (issue 8) and ISO 5894-like manholes (0.4…0.8 m × 0.6…1.3 m).
struct ManholeDetectorParams {
  // --- wall plane --------------------------------------------------------------------------------
  /// m, default 0.8. Half depth of the slab around the expected wall in which returns feed RANSAC; covers
  /// a prior off by 0.3 m plus 10 % of a 4 m compartment on each side.
  double wall_search_half_depth_m = 0.8;
  /// m, default 0.4. How far beyond the shared face (sideways, vertically) the wall is examined.
  double wall_region_margin_m = 0.4;
  /// deg, default 15. Largest angle between the fitted wall normal and the expected axis.
  double max_wall_tilt_deg = 15.0;
  /// default 200. RANSAC hypotheses per scan.
  std::uint32_t ransac_iterations = 200;
  /// default 3000. RANSAC scores hypotheses on at most this many slab returns (an even subsample).
  std::uint32_t ransac_max_points = 3000;
  /// m, default 0.03. Inlier distance to the plane (OS0 range precision ±1.5…5 cm, Ouster datasheet).
  double plane_inlier_m = 0.03;
  /// default 200. Fewer refined inliers than this: no wall found.
  std::uint32_t min_wall_inliers = 200;
  /// default 1. Seed of the RANSAC generator; it is re-seeded on every scan, so a detection depends only
  /// on its inputs.
  std::uint64_t seed = 1;

  // --- pixel classification ----------------------------------------------------------------------
  /// m, default 0.05. A return within this distance of the plane is wall; nearer to the sensor it is an
  /// occluder, farther it went through the plane.
  double wall_tolerance_m = 0.05;
  /// deg, default 75. Rays meeting the wall more obliquely than this (from its normal) are not used.
  double max_incidence_deg = 75.0;
  /// m, default 0.3. Rays meeting the wall nearer than this are not used (OS0 minimum range ≈ 0.3 m).
  double min_range_m = 0.3;

  // --- openings -----------------------------------------------------------------------------------
  /// default 6. Components with fewer through pixels are noise (dropouts, drain holes) and skipped.
  std::uint32_t min_open_pixels = 6;
  /// default 0.6. Share of the component's row/column ends that must be bounded by wall pixels (the
  /// rest may be occluded by stiffeners in front); below it the contour is not closed.
  double min_wall_boundary_fraction = 0.6;
  /// default 0.5. Edges are measured on rows (columns) within this central share of the opening's
  /// height (width); keeps rounded corners up to a quarter of the smaller side out of the measurement.
  double edge_band_fraction = 0.5;
  /// m, size window (width × height as the plane frame's horizontal × vertical). Defaults 0.35…1.2 ×
  /// 0.45…1.8: every manhole of issue 8 fits; a 2 m large opening and a drain hole do not.
  double min_width_m = 0.35;
  double max_width_m = 1.2;
  double min_height_m = 0.45;
  double max_height_m = 1.8;

  // --- empty-box check ----------------------------------------------------------------------------
  /// m, default 0.6. Depth behind the wall that must be free inside the opening.
  double empty_depth_m = 0.6;
  /// m, default 0.5. Depth in front of the wall that must be free inside the opening.
  double front_check_depth_m = 0.5;
  /// m, default 0.05. The box checked is the opening shrunk by this on every side (edge uncertainty).
  double box_margin_m = 0.05;
  /// m, default 0.3. Corner radius assumed when checking the box (a rounded corner's rim is not a block).
  double assumed_corner_radius_m = 0.3;
  /// default 0.05. Returns in the box, as a share of the component's pixels, above which it is blocked.
  double max_blocking_fraction = 0.05;

  /// default 8. Candidates reported per scan at most (the rest are counted as dropped).
  std::uint32_t max_candidates = 8;

  /// Every field finite and in range, the size window ordered; the message names the field.
  [[nodiscard]] Status validate() const;
};

/// The fitted wall, in the world frame. Points x on it satisfy normal_enu · x = offset_m.
struct WallPlane {
  Eigen::Vector3d normal_enu = Eigen::Vector3d::UnitX();       ///< unit, pointing into the next compartment
  double offset_m = 0.0;                                       ///< metres
  Eigen::Vector3d origin_enu = Eigen::Vector3d::Zero();        ///< middle of the searched part of the wall
  Eigen::Vector3d width_axis_enu = Eigen::Vector3d::UnitY();   ///< unit, horizontal, in the plane (u axis)
  Eigen::Vector3d height_axis_enu = Eigen::Vector3d::UnitZ();  ///< unit, in the plane, upwards (v axis)
  std::uint32_t inliers = 0;                                   ///< returns within plane_inlier_m
  double rms_m = 0.0;                                          ///< RMS distance of the inliers
};

/// One opening seen in one scan.
struct OpeningCandidate {
  Eigen::Vector3d centre_enu = Eigen::Vector3d::Zero();       ///< centre of the opening, on the wall plane
  Eigen::Vector3d normal_enu = Eigen::Vector3d::UnitX();      ///< unit, into the next compartment
  Eigen::Vector3d width_axis_enu = Eigen::Vector3d::UnitY();  ///< unit, horizontal, along the width
  double width_m = 0.0;                                       ///< horizontal size in the wall
  double height_m = 0.0;                                      ///< vertical size in the wall
  double plane_rms_m = 0.0;                                   ///< fit quality of the wall it is in
  std::uint32_t plane_inliers = 0;
  std::uint32_t open_pixels = 0;   ///< through pixels of its component
  std::uint32_t edge_samples = 0;  ///< wall-bounded row/column ends used to place its edges
};

enum class DetectionStatus : std::uint8_t {
  kOk,                 ///< a wall was found; candidates (possibly none) are valid
  kScanShapeMismatch,  ///< the scan's rings × columns differ from the ray table's
  kBadInput,           ///< non-finite pose or a hint without a shared wall (boxes diagonal or empty)
  kNoWall,             ///< too few returns on a plane near the expected wall
};

const char* to_string(DetectionStatus status);

/// What one detect() call saw. `candidates` points into the detector and is valid until the next call.
struct DetectionReport {
  DetectionStatus status = DetectionStatus::kNoWall;
  WallPlane wall;
  std::span<const OpeningCandidate> candidates;
  // Why components were not reported (for telemetry and tests):
  std::uint32_t components = 0;             ///< connected components of through pixels
  std::uint32_t rejected_small = 0;         ///< fewer than min_open_pixels
  std::uint32_t rejected_not_closed = 0;    ///< reaches the edge of the searched wall or lacks wall edges
  std::uint32_t rejected_size = 0;          ///< outside the size window
  std::uint32_t rejected_blocked = 0;       ///< failed the empty-box check
  std::uint32_t dropped_over_capacity = 0;  ///< good candidates beyond max_candidates
};

class ManholeDetector {
 public:
  /// Sizes every scratch buffer for `rays`. `params` must validate (asserted in debug builds; use
  /// ManholeDetectorParams::validate() at the configuration boundary).
  ManholeDetector(LidarRayTable rays, const ManholeDetectorParams& params);

  /// Detects openings in the wall named by `hint`. `world_from_sensor` is the pose of the frame of
  /// `scan.points_sensor` in the world. Never allocates; a bad input is a status, counted in
  /// rejected_scans().
  const DetectionReport& detect(const LidarScan& scan, const Pose& world_from_sensor, const WallHint& hint);

  [[nodiscard]] const ManholeDetectorParams& params() const { return params_; }
  [[nodiscard]] const LidarRayTable& rays() const { return rays_; }
  [[nodiscard]] std::uint64_t scans_processed() const { return scans_processed_; }
  [[nodiscard]] std::uint64_t rejected_scans() const { return rejected_scans_; }

 private:
  enum class PixelClass : std::uint8_t { kNotViewed, kOutside, kWall, kFront, kThrough };
  // Plain scratch types: the per-pixel loops stay cheap in unoptimised (sanitizer) builds too.
  struct Point3 {
    float x, y, z;
  };
  struct PlaneUv {
    float u, v;  ///< metres along width_axis_enu and height_axis_enu from the plane origin
  };
  struct ExpectedWall;
  struct EdgeSample {
    float open;  ///< coordinate of the open pixel at the boundary
    float wall;  ///< coordinate of the wall pixel beyond it
  };

  bool expected_wall(const WallHint& hint, ExpectedWall& out) const;
  bool fit_wall(const ExpectedWall& expected);
  void classify(const LidarScan& scan, const Pose& world_from_sensor);
  void find_openings();
  void measure_component(std::size_t begin, std::size_t end, std::int32_t label);

  LidarRayTable rays_;
  ManholeDetectorParams params_;
  DetectionReport report_;
  std::uint64_t scans_processed_ = 0;
  std::uint64_t rejected_scans_ = 0;

  // Scratch, sized at construction. Destaggered image order: ring · columns + destaggered column.
  std::vector<Point3> slab_points_;  ///< returns near the expected wall (RANSAC input), world frame
  std::uint32_t slab_count_ = 0;
  std::vector<PixelClass> class_;       ///< per destaggered pixel
  std::vector<PlaneUv> plane_uv_;       ///< ray/plane intersection (wall: the return), plane frame
  std::vector<std::int32_t> label_;     ///< component label per destaggered pixel, −1 = none
  std::vector<std::uint32_t> queue_;    ///< component pixels, in discovery order
  std::vector<PlaneUv> box_points_uv_;  ///< returns within the passage depth, projected, plane frame
  std::uint32_t box_point_count_ = 0;
  std::vector<std::uint32_t> row_min_;  ///< per ring: component pixel of least u (or kNone)
  std::vector<std::uint32_t> row_max_;
  std::vector<std::uint32_t> col_min_;  ///< per destaggered column: component pixel of least v
  std::vector<std::uint32_t> col_max_;
  std::vector<std::uint16_t> touched_columns_;
  std::vector<EdgeSample> edge_left_, edge_right_, edge_bottom_, edge_top_;
  std::vector<float> midpoints_;
  std::vector<OpeningCandidate> candidates_;  ///< capacity max_candidates
  std::uint32_t candidate_count_ = 0;

  // The plane frame of this scan.
  Eigen::Vector3d plane_origin_ = Eigen::Vector3d::Zero();
  Eigen::Vector2d region_min_uv_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d region_max_uv_ = Eigen::Vector2d::Zero();
};

}  // namespace ballast::mission

#pragma once
// Ray sets of the two sensors as the map queries use them, built once (allocating) and reused by every
// query (never allocating):
// - CameraRays: the visual sensor Y_V, a pinhole camera (DESIGN §1: FoV 85° × 64°, Flir Blackfly S) sampled
//   every `pixel_step_px` pixels;
// - LidarRays: a sparse ray set of the depth sensor Y_D for GBPlanner-style VolumeGain (Dang et al.,
//   "Graph-based subterranean exploration path planning", JFR 2020: gain by ray casting a subset of the
//   sensor's beams to a gain range).
// Directions are unit vectors in the sensor frame, body convention FLU: x forward (the camera's optical
// axis), y left, z up. The sensor's mounting and the robot pose go into the query's pose.
#include <cstdint>
#include <numbers>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "core/result.hpp"

namespace ballast::map {

struct CameraModel {
  double hfov_rad = 85.0 * std::numbers::pi / 180.0;  ///< (0, π): horizontal field of view
  double vfov_rad = 64.0 * std::numbers::pi / 180.0;  ///< (0, π): vertical field of view
  double max_range_m = 5.0;  ///< > 0: farthest surface the camera resolves; coverage marks up to here
  /// ≥ 0: coverage also marks the face a ray enters a voxel through (VoxelMap::seen_faces) when the voxel
  /// centre is within this; 0 = max_range_m. Set it to the distance the planner's gains count within.
  double side_range_m = 0.0;
  std::uint32_t image_width_px = 720;   ///< > 0
  std::uint32_t image_height_px = 540;  ///< > 0
  std::uint32_t pixel_step_px = 8;      ///< > 0: one ray every pixel_step_px pixels on both axes
  /// Unknown voxels stop a ray (they may hide the surface): conservative for coverage and gains alike.
  bool unknown_occludes = true;
};

class CameraRays {
 public:
  /// ceil(W / step) × ceil(H / step) rays through pixel centres; fails with the bad field named.
  static Result<CameraRays> create(const CameraModel& model);
  [[nodiscard]] const CameraModel& model() const { return model_; }
  [[nodiscard]] std::span<const Eigen::Vector3f> directions_camera() const { return dirs_; }

 private:
  CameraModel model_;
  std::vector<Eigen::Vector3f> dirs_;
};

class LidarRays {
 public:
  /// `elevation_rays` elevations evenly spread over [elevation_min_rad, elevation_max_rad] (both ends included)
  /// × `azimuth_rays` azimuths over 360°, cast to `range_m`.
  static Result<LidarRays> uniform(double elevation_min_rad, double elevation_max_rad, std::uint32_t elevation_rays,
                                   std::uint32_t azimuth_rays, double range_m);
  /// Every `ring_step`-th beam of a real sensor (Ouster beam_altitude_angles, degrees) × `azimuth_rays`.
  static Result<LidarRays> from_beam_altitudes(std::span<const double> beam_altitude_deg, std::uint32_t ring_step,
                                               std::uint32_t azimuth_rays, double range_m);
  [[nodiscard]] double range_m() const { return range_m_; }
  [[nodiscard]] std::span<const Eigen::Vector3f> directions_sensor() const { return dirs_; }

 private:
  double range_m_ = 0.0;
  std::vector<Eigen::Vector3f> dirs_;
};

}  // namespace ballast::map

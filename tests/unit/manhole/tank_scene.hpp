#pragma once
// A small analytic ray-caster for the manhole tests: two compartments separated by a steel plate wall
// with rounded-rectangle manholes, stiffeners and clutter on the wall, and an optional blocking plate,
// rendered into a LidarScan with the real OS0-64 beam geometry (rmf_os0_64.json, the unit flown in the
// tank trials) and the Ouster XYZ formula of DESIGN §4. Independent of mission/manhole/lidar_rays.cpp
// on purpose: the detector's ray table is checked against this, not derived from it.
//
// Scene frame ("wall frame"): x along the wall normal into the next compartment, y sideways, z up; the
// wall's front face (the robot's side) is x = 0, its back face x = plate_thickness_m. The current
// compartment is x ∈ [−current_length_m, 0], the next x ∈ [plate_thickness_m, … + next_length_m], both
// y ∈ [−width_m/2, width_m/2], z ∈ [0, height_m]. `world_from_wall` places the scene in the world.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/geometry.hpp"
#include "core/lidar_scan.hpp"
#include "mission/manhole/lidar_rays.hpp"
#include "mission/manhole/manhole_detector.hpp"

namespace ballast::test {

struct RoundedHole {
  double centre_y_m = 0.0;  ///< wall frame
  double centre_z_m = 0.0;
  double width_m = 0.6;
  double height_m = 0.8;
  double corner_radius_m = 0.15;
  [[nodiscard]] bool contains(double y, double z) const;
};

struct SolidBox {
  Eigen::Vector3d min_m;  ///< wall frame
  Eigen::Vector3d max_m;
};

struct TankScene {
  double current_length_m = 4.8;
  double next_length_m = 4.8;
  double width_m = 4.2;
  double height_m = 3.0;
  double plate_thickness_m = 0.012;
  std::vector<RoundedHole> holes;
  std::vector<SolidBox> solids;  ///< stiffeners, clutter, blocking plates
  bool next_returns = true;      ///< false: nothing beyond the wall returns (absorbing / out of range)
  Pose world_from_wall;

  /// Distance along the unit ray (world frame) to the first surface, or +inf.
  [[nodiscard]] double cast(const Eigen::Vector3d& origin_world, const Eigen::Vector3d& direction_world) const;
  /// The same for a ray given in the wall frame (plain arrays: cheap in sanitizer builds).
  [[nodiscard]] double cast_wall(const double o[3], const double d[3]) const;

  /// The blueprint boxes of the two compartments, in the world (exact; tests perturb them).
  [[nodiscard]] mission::CompartmentPrior current_prior() const;
  [[nodiscard]] mission::CompartmentPrior next_prior() const;
  [[nodiscard]] mission::WallHint hint() const { return {current_prior(), next_prior()}; }
  /// Centre of hole `i` on the wall's front face, and the wall normal, in the world.
  [[nodiscard]] Eigen::Vector3d hole_centre_world(std::size_t i) const;
  [[nodiscard]] Eigen::Vector3d normal_world() const;
  /// A point given in the wall frame, in the world.
  [[nodiscard]] Eigen::Vector3d to_world(const Eigen::Vector3d& p_wall) const {
    return world_from_wall.transform(p_wall);
  }

  /// Adds horizontal T-profile stiffeners (web depth_m deep, 0.1 m flange) on the robot's side of the wall
  /// every spacing_m from z0_m, cut `clearance_m` short of every hole they would cross.
  void add_stiffeners(double z0_m, double spacing_m, double depth_m, double clearance_m);
  /// A plate `gap_m` behind the wall covering hole `i` with `overlap_m` to spare on every side.
  void block_hole_behind(std::size_t i, double gap_m, double overlap_m);
};

/// The real OS0-64 of the field trials, read from the shared data (nlohmann-json).
struct OusterModel {
  std::vector<double> altitude_deg;
  std::vector<double> azimuth_deg;
  std::vector<int> pixel_shift_by_row;  ///< as in the metadata, for 512 columns
  std::uint16_t columns_per_frame = 0;
  double lidar_origin_to_beam_origin_mm = 0.0;
  Eigen::Matrix4d lidar_to_sensor = Eigen::Matrix4d::Identity();

  static OusterModel load_rmf_os0_64();
  [[nodiscard]] mission::OusterBeamIntrinsics intrinsics(std::uint16_t columns) const;
  [[nodiscard]] mission::LidarRayTable ray_table(std::uint16_t columns) const;
};

struct RenderOptions {
  std::uint16_t columns = 512;
  double range_noise_sigma_m = 0.01;  ///< Gaussian noise on every range
  double min_range_m = 0.3;           ///< OS0 minimum range: nearer returns read 0
  double max_range_m = 50.0;          ///< OS0-64 range to 80 % targets (datasheet: 50 m class)
  std::uint64_t seed = 7;
};

/// Renders one frame: ranges in millimetres from the lidar origin (as the sensor reports them), points
/// from the Ouster formula in the sensor frame, NaN and range 0 where nothing returned.
void render_scan(const TankScene& scene, const OusterModel& model, const Pose& world_from_sensor,
                 const RenderOptions& options, LidarScan& scan);

/// A sensor pose `distance_m` in front of the wall (wall frame x = −distance_m), at `lateral_m`, `z_m`,
/// with `yaw_deg` relative to facing the wall and a small pitch/roll.
Pose sensor_pose_facing_wall(const TankScene& scene, double distance_m, double lateral_m, double z_m, double yaw_deg,
                             double pitch_deg = 0.0, double roll_deg = 0.0);

}  // namespace ballast::test

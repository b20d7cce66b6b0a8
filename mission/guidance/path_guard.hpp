#pragma once
// The path guard: the last check between a planned path and the structure, on the LiDAR's own returns rather than
// on the map. Every planner checks its paths against the voxel map, and the map can be wrong where the structure
// is thin: a 10 mm web or a bulb's lower edge that fills a few centimetres of a voxel is passed by far more rays
// than hit it, and OctoMap's update then frees the voxel (random layout seed 42 at 0.1 m: a ceiling longitudinal's
// bulb, 0.2 m deep, was free in the map for 0.6 m of its length; a GVI viewpoint was planned under it and the robot
// flew into its lower edge). The returns still show it. So on every scan during a flight, the path ahead — from
// guidance's reference over the distance the vehicle needs to stop — is swept with the bare body box, and a flight
// whose sweep holds several returns is stopped there (docs/mission.md, "The path guard").
//
// Pure and allocation-free: the caller passes the scan's points and the path.
#include <cstddef>
#include <cstdint>
#include <span>

#include <Eigen/Core>

#include "core/geometry.hpp"
#include "core/result.hpp"
#include "mission/guidance/path.hpp"

namespace ballast::mission {

struct PathGuardConfig {
  /// The body's half extents (m): the bare body, no planning margin (the RMF-Owl: 0.38 × 0.38 × 0.24 m).
  Eigen::Vector3d body_half_m{0.19, 0.19, 0.12};
  /// ≥ 0, < the smallest half extent: a return counts only this far inside the body's faces (range noise: the
  /// simulated OS0's σ is 0.01 m, and a wall the path passes a few centimetres from must not stop it).
  double allowance_m = 0.015;
  /// ≥ 1: returns in the sweep that stop the flight (one stray return does not).
  std::uint32_t min_points = 3;
  /// > 0: time from the returns to the vehicle braking (a scan period and a control tick).
  double latency_s = 0.15;
  /// > 0: the braking the stop is counted with (guidance's gentlest: its stop deceleration).
  double brake_accel_mps2 = 1.0;
  /// ≥ 0: the sweep reaches at least this far ahead of the vehicle. More than the stopping distance: the LiDAR
  /// (±45° of elevation on the OS0) no longer sees a bulb right above the body, so a climb under it must be in
  /// the sweep while the vehicle is still a few decimetres away (seed 42: 0.35 m along, 0.2 m up).
  double min_lookahead_m = 0.8;
  /// > 0: spacing of the body positions along the sweep (≤ the allowance's scale keeps the sweep gap-free).
  double sample_step_m = 0.05;
};

/// Ok, or the first bad field ("path_guard.allowance_m must be ≥ 0 and < the body's smallest half extent, got …").
Status validate(const PathGuardConfig& config);

struct PathGuardVerdict {
  bool blocked = false;
  std::uint32_t points = 0;          ///< returns inside the sweep
  double lookahead_m = 0.0;          ///< how far along the path the sweep reached
  double ahead_m = 0.0;              ///< blocked: along-path distance from the sweep's start to the first body hit
  Eigen::Vector3d point_m{0, 0, 0};  ///< blocked: the first return found inside (world)
  Eigen::Vector3d body_m{0, 0, 0};   ///< blocked: the body position along the path it lies in (world)
};

/// The sweep's length ahead of the reference at `speed_mps`: latency · v + v² / (2 a), at least min_lookahead_m.
double path_guard_lookahead_m(const PathGuardConfig& config, double speed_mps);

/// Sweeps the body box at `yaw_rad` along `path` from arc length `progress_m` (where the vehicle is along it:
/// guidance's reference, PathFollower::progress_m, less the reference's lead, tracking_error_m — the reference
/// leads the vehicle, and may already be past a climb the vehicle has still to make) over
/// path_guard_lookahead_m(speed), and counts the finite `points_sensor` (one scan,
/// sensor frame) that fall inside it, mapped to the world by `world_from_sensor`. Points farther than the sweep can
/// reach are skipped at once. Blocked when the count reaches min_points.
PathGuardVerdict check_path_ahead(const PathGuardConfig& config, std::span<const Waypoint> path, double progress_m,
                                  double speed_mps, double yaw_rad, std::span<const Eigen::Vector3f> points_sensor,
                                  const Pose& world_from_sensor);

}  // namespace ballast::mission

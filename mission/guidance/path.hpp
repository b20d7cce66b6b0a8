#pragma once
// Paths as the planners hand them to guidance (VE local paths, the GVI tour, transit, manhole traversal).
// World frame ENU, metres, radians.
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

namespace ballast::mission {

enum class YawMode : std::uint8_t {
  kAlongPath,  ///< face the direction of travel (rate-limited); at a stop, keep the last heading
  kFixed,      ///< turn to `yaw_rad` while flying towards this waypoint (viewpoints, manhole alignment)
};

struct Waypoint {
  Eigen::Vector3d position_enu_m = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;  ///< used with YawMode::kFixed
  YawMode yaw_mode = YawMode::kAlongPath;
  double max_speed_mps = 0.0;  ///< speed limit on the segment ending here; 0 = the nominal speed
  bool stop = false;           ///< come to rest here (and reach the yaw) before going on
  double dwell_s = 0.0;        ///< time to hold at a stop once reached (e.g. a camera viewpoint)
  /// > 0: this corner's arc (GuidanceConfig::corner_blend_m) may pass up to this far inside the corner point, in
  /// place of GuidanceConfig::corner_blend_tolerance_m; 0 = the guidance's. A planner sets it where it has checked
  /// the robot box free along the wider arc (GVI: widen_corner_arcs); the arc is then flown faster (√(a·R)).
  double blend_tolerance_m = 0.0;
};

using Path = std::vector<Waypoint>;

/// Sum of the straight segments' lengths (m).
double path_length_m(std::span<const Waypoint> path);

/// The axis-aligned heading (0, π/2, π or −π/2, in (−π, π]) nearest `yaw_rad`: the headings at which a square
/// body fills exactly its axis-aligned collision box.
[[nodiscard]] double nearest_axis_heading(double yaw_rad);

/// Every waypoint of `path` held at `yaw_rad` (YawMode::kFixed). For a path checked with the axis-aligned robot
/// box (the global graph's routes), flown at an axis-aligned heading: with the yaw along the path the body would
/// swing its corners out past the box wherever the path runs diagonally.
void hold_heading(std::span<Waypoint> path, double yaw_rad);

}  // namespace ballast::mission

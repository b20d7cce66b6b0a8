#include "mission/guidance/path.hpp"

#include <cmath>
#include <numbers>

namespace ballast::mission {

double path_length_m(std::span<const Waypoint> path) {
  double length_m = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i) {
    length_m += (path[i].position_enu_m - path[i - 1].position_enu_m).norm();
  }
  return length_m;
}

double nearest_axis_heading(double yaw_rad) {
  constexpr double kQuarter = 0.5 * std::numbers::pi;
  if (!std::isfinite(yaw_rad)) return 0.0;
  const double snapped = kQuarter * std::round(std::remainder(yaw_rad, 2.0 * std::numbers::pi) / kQuarter);
  return snapped <= -std::numbers::pi + 1e-12 ? std::numbers::pi : snapped;
}

void hold_heading(std::span<Waypoint> path, double yaw_rad) {
  for (Waypoint& w : path) {
    w.yaw_mode = YawMode::kFixed;
    w.yaw_rad = yaw_rad;
  }
}

}  // namespace ballast::mission

#include "mission/guidance/path.hpp"

namespace ballast::mission {

double path_length_m(std::span<const Waypoint> path) {
  double length_m = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i) {
    length_m += (path[i].position_enu_m - path[i - 1].position_enu_m).norm();
  }
  return length_m;
}

}  // namespace ballast::mission

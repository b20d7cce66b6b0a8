#include "mission/map/map_config.hpp"

#include <cmath>
#include <sstream>
#include <string>

namespace ballast::map {
namespace {

Status field_error(const char* field, double value, const char* rule) {
  std::ostringstream msg;
  msg << "map." << field << " " << rule << ", got " << value;
  return Error{msg.str()};
}

bool finite(double v) { return std::isfinite(v); }

}  // namespace

Status validate(const MapConfig& c) {
  if (!(finite(c.resolution_m) && c.resolution_m > 0.0))
    return field_error("resolution_m", c.resolution_m, "must be > 0");
  if (!c.bounds_world.valid()) {
    std::ostringstream msg;
    msg << "map.bounds_world must have finite min <= max on every axis, got min (" << c.bounds_world.min_m.transpose()
        << ") max (" << c.bounds_world.max_m.transpose() << ")";
    return Error{msg.str()};
  }
  if (!(finite(c.margin_m) && c.margin_m >= 0.0)) return field_error("margin_m", c.margin_m, "must be >= 0");
  const OccupancyModel& o = c.occupancy;
  if (!(o.prob_hit > 0.5 && o.prob_hit < 1.0))
    return field_error("occupancy.prob_hit", o.prob_hit, "must be in (0.5, 1)");
  if (!(o.prob_miss > 0.0 && o.prob_miss < 0.5)) {
    return field_error("occupancy.prob_miss", o.prob_miss, "must be in (0, 0.5)");
  }
  if (!(o.occupancy_threshold > 0.0 && o.occupancy_threshold < 1.0)) {
    return field_error("occupancy.occupancy_threshold", o.occupancy_threshold, "must be in (0, 1)");
  }
  if (!(o.clamp_min > 0.0 && o.clamp_min < o.occupancy_threshold)) {
    return field_error("occupancy.clamp_min", o.clamp_min, "must be in (0, occupancy_threshold)");
  }
  if (!(o.clamp_max > o.occupancy_threshold && o.clamp_max < 1.0)) {
    return field_error("occupancy.clamp_max", o.clamp_max, "must be in (occupancy_threshold, 1)");
  }
  if (!(finite(c.max_range_m) && c.max_range_m > 0.0)) return field_error("max_range_m", c.max_range_m, "must be > 0");
  if (!(finite(c.min_range_m) && c.min_range_m >= 0.0 && c.min_range_m < c.max_range_m)) {
    return field_error("min_range_m", c.min_range_m, "must be in [0, max_range_m)");
  }
  if (!(finite(c.no_return_carve_range_m) && c.no_return_carve_range_m >= 0.0 &&
        c.no_return_carve_range_m <= c.max_range_m)) {
    return field_error("no_return_carve_range_m", c.no_return_carve_range_m, "must be in [0, max_range_m]");
  }
  if (c.max_points_per_scan == 0) return field_error("max_points_per_scan", 0, "must be > 0");
  if (c.hold_after_returns > 0xFFFF) {  // a voxel's return count saturates there
    return field_error("hold_after_returns", static_cast<double>(c.hold_after_returns), "must be in [0, 65535]");
  }
  return {};
}

Aabb bounding_box(const Aabb* boxes, std::size_t count) {
  if (count == 0) return {};
  Aabb out = boxes[0];
  for (std::size_t i = 1; i < count; ++i) out = out.merged(boxes[i]);
  return out;
}

}  // namespace ballast::map

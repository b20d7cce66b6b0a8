#include "mission/map/sensor_models.hpp"

#include <cmath>
#include <sstream>

namespace ballast::map {
namespace {

Error field_error(const char* field, double value, const char* rule) {
  std::ostringstream msg;
  msg << field << " " << rule << ", got " << value;
  return Error{msg.str()};
}

Eigen::Vector3f direction_of(double azimuth_rad, double elevation_rad) {
  return Eigen::Vector3d(std::cos(elevation_rad) * std::cos(azimuth_rad),
                         std::cos(elevation_rad) * std::sin(azimuth_rad), std::sin(elevation_rad))
      .cast<float>();
}

}  // namespace

Result<CameraRays> CameraRays::create(const CameraModel& m) {
  if (!(m.hfov_rad > 0.0 && m.hfov_rad < std::numbers::pi))
    return field_error("camera.hfov_rad", m.hfov_rad, "must be in (0, pi)");
  if (!(m.vfov_rad > 0.0 && m.vfov_rad < std::numbers::pi))
    return field_error("camera.vfov_rad", m.vfov_rad, "must be in (0, pi)");
  if (!(std::isfinite(m.max_range_m) && m.max_range_m > 0.0)) {
    return field_error("camera.max_range_m", m.max_range_m, "must be > 0");
  }
  if (!(std::isfinite(m.side_range_m) && m.side_range_m >= 0.0)) {
    return field_error("camera.side_range_m", m.side_range_m, "must be >= 0");
  }
  if (m.image_width_px == 0) return field_error("camera.image_width_px", 0, "must be > 0");
  if (m.image_height_px == 0) return field_error("camera.image_height_px", 0, "must be > 0");
  if (m.pixel_step_px == 0) return field_error("camera.pixel_step_px", 0, "must be > 0");
  CameraRays rays;
  rays.model_ = m;
  const double w = m.image_width_px;
  const double h = m.image_height_px;
  const double fx = 0.5 * w / std::tan(0.5 * m.hfov_rad);  // pinhole focal lengths in pixels
  const double fy = 0.5 * h / std::tan(0.5 * m.vfov_rad);
  const std::uint32_t cols = (m.image_width_px + m.pixel_step_px - 1) / m.pixel_step_px;
  const std::uint32_t rows = (m.image_height_px + m.pixel_step_px - 1) / m.pixel_step_px;
  rays.dirs_.reserve(static_cast<std::size_t>(cols) * rows);
  for (std::uint32_t r = 0; r < rows; ++r) {
    // Sample the middle pixel of each step × step cell (clamped to the image), so the set is symmetric.
    const double v = std::min(h - 1.0, r * static_cast<double>(m.pixel_step_px) + 0.5 * (m.pixel_step_px - 1)) + 0.5;
    for (std::uint32_t c = 0; c < cols; ++c) {
      const double u = std::min(w - 1.0, c * static_cast<double>(m.pixel_step_px) + 0.5 * (m.pixel_step_px - 1)) + 0.5;
      // Image u to the right, v down; camera frame x forward, y left, z up.
      const Eigen::Vector3d d(1.0, -(u - 0.5 * w) / fx, -(v - 0.5 * h) / fy);
      rays.dirs_.push_back(d.normalized().cast<float>());
    }
  }
  return rays;
}

Result<LidarRays> LidarRays::uniform(double elevation_min_rad, double elevation_max_rad, std::uint32_t elevation_rays,
                                     std::uint32_t azimuth_rays, double range_m) {
  if (!(elevation_min_rad >= -std::numbers::pi / 2 && elevation_min_rad <= elevation_max_rad &&
        elevation_max_rad <= std::numbers::pi / 2)) {
    return field_error("lidar_rays.elevation_min_rad", elevation_min_rad, "must satisfy -pi/2 <= min <= max <= pi/2");
  }
  if (elevation_rays == 0) return field_error("lidar_rays.elevation_rays", 0, "must be > 0");
  if (azimuth_rays == 0) return field_error("lidar_rays.azimuth_rays", 0, "must be > 0");
  if (!(std::isfinite(range_m) && range_m > 0.0)) return field_error("lidar_rays.range_m", range_m, "must be > 0");
  LidarRays rays;
  rays.range_m_ = range_m;
  rays.dirs_.reserve(static_cast<std::size_t>(elevation_rays) * azimuth_rays);
  for (std::uint32_t e = 0; e < elevation_rays; ++e) {
    const double el = elevation_rays == 1 ? 0.5 * (elevation_min_rad + elevation_max_rad)
                                          : elevation_min_rad + (elevation_max_rad - elevation_min_rad) * e /
                                                                    static_cast<double>(elevation_rays - 1);
    for (std::uint32_t a = 0; a < azimuth_rays; ++a) {
      rays.dirs_.push_back(direction_of(2.0 * std::numbers::pi * a / azimuth_rays, el));
    }
  }
  return rays;
}

Result<LidarRays> LidarRays::from_beam_altitudes(std::span<const double> beam_altitude_deg, std::uint32_t ring_step,
                                                 std::uint32_t azimuth_rays, double range_m) {
  if (beam_altitude_deg.empty()) return Error{"lidar_rays.beam_altitude_deg must not be empty"};
  if (ring_step == 0) return field_error("lidar_rays.ring_step", 0, "must be > 0");
  if (azimuth_rays == 0) return field_error("lidar_rays.azimuth_rays", 0, "must be > 0");
  if (!(std::isfinite(range_m) && range_m > 0.0)) return field_error("lidar_rays.range_m", range_m, "must be > 0");
  LidarRays rays;
  rays.range_m_ = range_m;
  for (std::size_t ring = 0; ring < beam_altitude_deg.size(); ring += ring_step) {
    const double alt = beam_altitude_deg[ring];
    if (!(std::isfinite(alt) && std::abs(alt) <= 90.0)) {
      return field_error("lidar_rays.beam_altitude_deg[]", alt, "must be in [-90, 90] degrees");
    }
    for (std::uint32_t a = 0; a < azimuth_rays; ++a) {
      rays.dirs_.push_back(direction_of(2.0 * std::numbers::pi * a / azimuth_rays, alt * std::numbers::pi / 180.0));
    }
  }
  return rays;
}

}  // namespace ballast::map

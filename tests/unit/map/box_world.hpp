#pragma once
// Test and benchmark scenes for the map: a box compartment seen from inside, optional box obstacles (pillars),
// and an Ouster-like beam model (uniform, or the real OS0-64 beam angles of ../shared/data/ouster).
// Exact ray/box intersection, no noise: the expected map is known voxel for voxel.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "core/geometry.hpp"
#include "mission/map/grid.hpp"

namespace ballast::test::map_scene {

using ballast::map::Aabb;

/// Beam directions of a spinning LiDAR in its sensor frame (x forward, z up), image order ring-major as
/// LidarScan: index = ring * columns + column. Azimuth of column c = 2π c / columns − beam azimuth offset.
inline std::vector<Eigen::Vector3f> beam_directions(const std::vector<double>& altitude_deg,
                                                    const std::vector<double>& azimuth_offset_deg,
                                                    std::size_t columns) {
  std::vector<Eigen::Vector3f> dirs;
  dirs.reserve(altitude_deg.size() * columns);
  for (std::size_t ring = 0; ring < altitude_deg.size(); ++ring) {
    const double phi = altitude_deg[ring] * std::numbers::pi / 180.0;
    const double offset = azimuth_offset_deg.empty() ? 0.0 : azimuth_offset_deg[ring] * std::numbers::pi / 180.0;
    for (std::size_t c = 0; c < columns; ++c) {
      const double theta = 2.0 * std::numbers::pi * static_cast<double>(c) / static_cast<double>(columns) - offset;
      dirs.emplace_back(Eigen::Vector3d(std::cos(phi) * std::cos(theta), std::cos(phi) * std::sin(theta), std::sin(phi))
                            .cast<float>());
    }
  }
  return dirs;
}

/// `rings` beams evenly over `vfov_deg` centred on the horizon (ring 0 on top, as Ouster).
inline std::vector<double> uniform_altitudes_deg(std::size_t rings, double vfov_deg) {
  std::vector<double> alt(rings);
  for (std::size_t r = 0; r < rings; ++r) {
    alt[r] = rings == 1 ? 0.0 : 0.5 * vfov_deg - vfov_deg * static_cast<double>(r) / static_cast<double>(rings - 1);
  }
  return alt;
}

struct BeamAngles {
  std::vector<double> altitude_deg;
  std::vector<double> azimuth_deg;
};

/// Reads beam_altitude_angles / beam_azimuth_angles (top level or under beam_intrinsics) of an Ouster metadata
/// file. Throws with the file name on a missing or malformed file (test/bench code only).
inline BeamAngles read_ouster_beams(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  const nlohmann::json j = nlohmann::json::parse(in);
  const nlohmann::json& b = j.contains("beam_intrinsics") ? j.at("beam_intrinsics") : j;
  BeamAngles out;
  out.altitude_deg = b.at("beam_altitude_angles").get<std::vector<double>>();
  out.azimuth_deg = b.at("beam_azimuth_angles").get<std::vector<double>>();
  if (out.altitude_deg.empty() || out.altitude_deg.size() != out.azimuth_deg.size()) {
    throw std::runtime_error(path.string() + ": beam angle arrays are empty or of different lengths");
  }
  return out;
}

/// The scene: the inside faces of `room` and the outside faces of each obstacle box.
struct BoxWorld {
  Aabb room;
  std::vector<Aabb> obstacles;

  /// Distance along unit `dir` from `origin` (inside the room, outside every obstacle) to the first surface.
  [[nodiscard]] double cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const {
    double best = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 3; ++k) {  // room walls from inside
      if (dir[k] > 0) best = std::min(best, (room.max_m[k] - origin[k]) / dir[k]);
      if (dir[k] < 0) best = std::min(best, (room.min_m[k] - origin[k]) / dir[k]);
    }
    for (const Aabb& b : obstacles) {  // slab test
      double t0 = 0.0;
      double t1 = std::numeric_limits<double>::infinity();
      bool miss = false;
      for (int k = 0; k < 3 && !miss; ++k) {
        if (dir[k] == 0.0) {
          miss = origin[k] < b.min_m[k] || origin[k] > b.max_m[k];
          continue;
        }
        double a = (b.min_m[k] - origin[k]) / dir[k];
        double c = (b.max_m[k] - origin[k]) / dir[k];
        if (a > c) std::swap(a, c);
        t0 = std::max(t0, a);
        t1 = std::min(t1, c);
        miss = t0 > t1;
      }
      if (!miss) best = std::min(best, t0);
    }
    return best;
  }

  /// One scan: for each beam direction (sensor frame) the return point in the sensor frame, NaN where the
  /// surface is beyond `max_return_m` (no return).
  void scan(const Pose& sensor_pose_world, const std::vector<Eigen::Vector3f>& dirs_sensor, double max_return_m,
            std::vector<Eigen::Vector3f>& points_sensor) const {
    points_sensor.resize(dirs_sensor.size());
    const Eigen::Matrix3d r = sensor_pose_world.orientation.toRotationMatrix();
    for (std::size_t i = 0; i < dirs_sensor.size(); ++i) {
      const Eigen::Vector3d d = dirs_sensor[i].cast<double>().normalized();
      const double t = cast(sensor_pose_world.position, r * d);
      points_sensor[i] = t <= max_return_m ? Eigen::Vector3f((d * t).cast<float>())
                                           : Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
    }
  }
};

/// The compartment: 4.0 × 3.5 × 3.0 m, its corner off the voxel lattice so no wall lies on a voxel
/// face (which would make the voxel of a return a coin toss between two implementations).
inline BoxWorld compartment() { return {{{0.013, 0.027, 0.011}, {4.013, 3.527, 3.011}}, {}}; }

/// A sensor pose inside the compartment, off-centre, yawed and slightly tilted.
inline Pose compartment_sensor_pose() {
  Pose p;
  p.position = {1.93, 1.71, 1.38};
  p.orientation = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()) *
                  Eigen::AngleAxisd(-0.03, Eigen::Vector3d::UnitX());
  return p;
}

}  // namespace ballast::test::map_scene

#pragma once
// Ouster OS0 model. Beam geometry from the sensor's metadata JSON and the XYZ formula of DESIGN §4:
//   θe = 2π(1 − enc/90112), θa = −2π·az/360, φ = 2π·alt/360, n = lidar_origin_to_beam_origin_mm,
//   x = (r−n)cos(θe+θa)cosφ + n·cosθe, y = (r−n)sin(θe+θa)cosφ + n·sinθe, z = (r−n)sinφ,
// then lidar_to_sensor_transform. So a return at range r lies on the ray from the beam origin
// (n·cosθe, n·sinθe, 0) along the unit direction of the beam, at distance r − n: the simulator casts
// exactly that ray, adds range noise, quantises to millimetres like the sensor, and recomputes the
// point from the quantised range with the same formula the driver uses.
#include <cstdint>
#include <filesystem>
#include <vector>

#include <Eigen/Core>

#include "core/geometry.hpp"
#include "core/lidar_scan.hpp"
#include "core/result.hpp"
#include "sim/ray_scene.hpp"
#include "sim/rng.hpp"
#include "sim/scenario.hpp"

namespace ballast::sim {

/// The part of an Ouster metadata file the simulator needs.
struct LidarIntrinsics {
  std::vector<double> altitude_deg;  ///< per beam, ring 0 first (the top beam)
  std::vector<double> azimuth_deg;
  double origin_to_beam_origin_mm = 0;
  Eigen::Matrix4d lidar_to_sensor = Eigen::Matrix4d::Identity();  ///< translation in mm (as in the file)

  /// Reads `beam_altitude_angles` / `beam_azimuth_angles` (top level or under `beam_intrinsics`),
  /// `lidar_origin_to_beam_origin_mm` and `lidar_to_sensor_transform` (top level or under
  /// `lidar_intrinsics`). Errors name the file and the key.
  static Result<LidarIntrinsics> load(const std::filesystem::path& path);
  [[nodiscard]] std::size_t rings() const { return altitude_deg.size(); }
};

class LidarModel {
 public:
  static constexpr std::uint32_t kEncoderTicksPerRev = 90112;

  LidarModel(const LidarSpec& spec, const LidarIntrinsics& intrinsics, std::uint64_t seed);

  [[nodiscard]] std::uint16_t rings() const { return rings_; }
  [[nodiscard]] std::uint16_t columns() const { return columns_; }
  [[nodiscard]] TimeNs frame_period_ns() const { return frame_period_ns_; }
  /// Time of column `c` relative to the start of its frame.
  [[nodiscard]] TimeNs column_offset_ns(std::size_t c) const {
    return static_cast<TimeNs>(c) * frame_period_ns_ / static_cast<TimeNs>(columns_);
  }
  /// The sensor frame in the body frame (FLU), from the scenario's mount.
  [[nodiscard]] const Pose& body_to_sensor() const { return body_to_sensor_; }

  /// Sizes `scan` for this sensor (the only call that allocates).
  void prepare(LidarScan& scan) const { scan.reset(rings_, columns_); }
  /// Fills column `c` of `scan`, taken with the sensor frame at `world_sensor` at time `stamp_ns`.
  /// Does not allocate.
  void cast_column(const RayScene& scene, const WorldGeometry& geometry, const Pose& world_sensor, std::size_t c,
                   TimeNs stamp_ns, LidarScan& scan);

  /// Unit beam direction and beam origin (m) of pixel (ring, column) in the sensor frame.
  [[nodiscard]] Eigen::Vector3f direction_sensor(std::size_t ring, std::size_t column) const {
    return directions_[column * rings_ + ring];
  }
  [[nodiscard]] Eigen::Vector3f origin_sensor(std::size_t column) const { return origins_[column]; }
  [[nodiscard]] float origin_to_beam_origin_m() const { return beam_offset_m_; }

 private:
  LidarSpec spec_;
  std::uint16_t rings_ = 0;
  std::uint16_t columns_ = 0;
  TimeNs frame_period_ns_ = 0;
  float beam_offset_m_ = 0;
  Pose body_to_sensor_;
  std::vector<Eigen::Vector3f> directions_;  // column-major: [column * rings + ring]
  std::vector<Eigen::Vector3f> origins_;     // per column
  RayBatch batch_;
  std::vector<float> distance_;
  std::vector<std::uint32_t> triangle_;
  Rng rng_;
};

}  // namespace ballast::sim
